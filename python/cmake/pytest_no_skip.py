"""pytest plugin for the ctest run of python/tests (python/CMakeLists.txt): a skipped test or
module is a failure there, so that a missing package or program fails `ctest` instead of
silently running fewer tests. Not used when pytest is run by hand."""

import pytest


def _fail(report, what):
    report.outcome = "failed"
    report.longrepr = f"{what} skipped under ctest (a skip there is a failure): {report.longrepr}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.skipped and not hasattr(report, "wasxfail"):
        _fail(report, item.nodeid)


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    report = outcome.get_result()
    if report.skipped:
        _fail(report, collector.nodeid)
