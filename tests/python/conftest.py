"""Shared fixtures of the binding's tests, and the rule that a skipped test fails the run
when ENDONAV_NO_SKIP=1 (as .ci/run sets it): a binding test that cannot run is a failure
to notice, not a pass."""

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def root() -> Path:
    return ROOT


def pytest_sessionfinish(session, exitstatus):
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    skipped = reporter.stats.get("skipped", []) if reporter else []
    if os.environ.get("ENDONAV_NO_SKIP") == "1" and skipped:
        print(f"\n{len(skipped)} binding test(s) skipped with ENDONAV_NO_SKIP=1: failing")
        session.exitstatus = 1
