"""Every test runs with numpy floating-point errors raised (warnings are errors: pyproject)."""

import os

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=200, deadline=None)
settings.register_profile("default", max_examples=100, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "default")

# the suite's workers share the cores already (-n auto): each run's steps on one thread (engine/compiled/driver.threads;
# tests/test_threads.py runs them on several and checks the results are the same)
os.environ.setdefault("FIBRILLAR_THREADS", "1")


def pytest_configure(config):
    """FIBRILLAR_TEST_PROFILE=<folder>: log each test's compilations and bound engines (tests/compile_profile.py)."""
    folder = os.environ.get("FIBRILLAR_TEST_PROFILE")
    if folder:
        from pathlib import Path

        from compile_profile import CompileProfile

        config.pluginmanager.register(CompileProfile(Path(folder)), "fibrillar-compile-profile")


@pytest.fixture(autouse=True)
def _numpy_errors_raise():
    with np.errstate(all="raise"):
        yield


@pytest.fixture(scope="session")
def registry():
    from fibrillar.plugins.registry import get_registry

    return get_registry()


@pytest.fixture(scope="session")
def laws(registry):
    """One instance of every registered law, with its Table 1 defaults."""
    return {name: entry.cls.with_defaults() for name, entry in registry.laws.items()}
