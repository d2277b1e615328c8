# The regression compare of suite summaries (the report itself is reports/make_report.py).
qusi_library(qusi_reports
  SOURCES regression.cpp
  DEPS qusi_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
