# meshgen/: element generation (Sect. 5 of the model text): domains from mesh-spec files or GSHHG
# coastlines, a map projection (PROJ), a graded Delaunay point set and its Voronoi dual (CGAL),
# clipping to the ice region, merging of small or thin pieces, coastal boundary elements, and the
# element file. CGAL is confined to delaunay.cpp, PROJ to projection.cpp and Boost.Geometry to
# landfast.cpp (heavy or optional-looking dependencies kept in adapter files, STYLE.md).
find_package(PROJ 9 REQUIRED CONFIG)
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
find_package(CGAL REQUIRED)

qusi_library(qusi_meshgen
  SOURCES spec.cpp cut.cpp gshhg.cpp projection.cpp region.cpp segment_tree.cpp size_function.cpp
          delaunay.cpp tessellate.cpp timestep.cpp coast.cpp landfast.cpp mesh.cpp quality.cpp
          estimate.cpp
  DEPS qusi_core
  PRIVATE_DEPS tomlplusplus::tomlplusplus PROJ::proj CGAL::CGAL nlohmann_json::nlohmann_json
               Boost::headers)
# The report's plot script (scripts/plot_mesh.py), located from the source tree.
target_compile_definitions(qusi_meshgen PRIVATE QUSI_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
