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


#: the engines most of the suite binds, compiled before the first test by one worker each (under xdist): else both
#: workers' first tests compile the same one at once (about 40 s of CPU each). gw0: the bundled laws on the analytic
#: surfaces; gw1: the engine of pointers, then the paper's scheme's step loop on it (docs/model.md 10)
WARM = {
    "gw0": [("fig5-jkr.toml", {})],
    "gw1": [("self-affine-jkr.toml", {}), ("self-affine-jkr.toml", {"numerics": {"scheme": "paper"}})],
}


def pytest_sessionstart(session):
    """Under xdist, this worker's share of WARM: a run of 3 fibres each (a second or two where the engine is cached)."""
    from pathlib import Path

    scenes = WARM.get(os.environ.get("PYTEST_XDIST_WORKER", ""), [])
    if not scenes or os.environ.get("NUMBA_DISABLE_JIT") == "1":
        return
    import tomllib

    from fibrillar import scene_from_dict, simulate

    examples = Path(__file__).resolve().parents[1] / "examples"
    for name, tables in scenes:
        data = tomllib.loads((examples / name).read_text())
        data.setdefault("array", {})["count"] = 3
        for table, values in tables.items():
            data.setdefault(table, {}).update(values)
        try:
            simulate(scene_from_dict(data, base_dir=examples))
        except Exception:  # noqa: S110  a warm-up only: the tests that bind the engine report what stops it
            pass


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
