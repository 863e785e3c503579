"""Where the test suite's time goes: a pytest plugin, on only when ``FIBRILLAR_TEST_PROFILE`` names a folder.

For every test it writes one JSON line to ``<folder>/<worker>.jsonl``: its node id, wall and CPU time
(setup, call and teardown), the CPU and wall time numba spent compiling in it (the outermost
compilations only, each with the function that started it), and every bound engine the test asked for
(``fibrillar.engine.compiled.build.engine_steps``: its key, the kernels it binds, and whether it was
compiled or cached already when it was bound). Each worker ends with a line of its process's totals.
``python tests/compile_profile.py <folder>`` summarises a run: the engines compiled, by whom and how
often, and the tests that compiled most. Used for docs/performance.md, "The test suite"::

    FIBRILLAR_TEST_PROFILE=/tmp/prof FIBRILLAR_CACHE_DIR=$(mktemp -d) NUMBA_CACHE_DIR=$(mktemp -d) pytest
"""

from __future__ import annotations

import json
import os
import resource
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest


class _Compiles:
    """A numba event listener that sums the outermost compilations (``numba:compile`` nests: a function's
    callees compile inside it) and names the function that started each."""

    def __init__(self):
        self.depth = 0
        self.started = (0.0, 0.0)
        self.done: list[tuple[str, float, float]] = []  # (function, wall s, CPU s)
        self.name = ""

    def on_start(self, event):
        if self.depth == 0:
            dispatcher = event.data["dispatcher"]
            func = getattr(dispatcher, "py_func", None)
            self.name = f"{getattr(func, '__module__', '?')}.{getattr(func, '__qualname__', '?')}"
            self.started = (time.perf_counter(), time.process_time())
        self.depth += 1

    def on_end(self, event):
        self.depth -= 1
        if self.depth == 0:
            wall, cpu = self.started
            self.done.append((self.name, time.perf_counter() - wall, time.process_time() - cpu))

    def take(self):
        done, self.done = self.done, []
        return done


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class CompileProfile:
    def __init__(self, folder: Path):
        from numba.core import event

        self.worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        folder.mkdir(parents=True, exist_ok=True)
        self.out = (folder / f"{self.worker}.jsonl").open("a")
        self.compiles = _Compiles()
        compiles = self.compiles

        class Listener(event.Listener):
            def on_start(self, e):
                compiles.on_start(e)

            def on_end(self, e):
                compiles.on_end(e)

        event.register("numba:compile", Listener())
        self.engines: list[dict] = []
        self._patch()

    def _patch(self):
        from fibrillar.engine.compiled import build, driver

        original = driver.engine_steps

        def engine_steps(*args, **kwargs):
            known = set(build._BOUND)
            steps = original(*args, **kwargs)
            key = steps.__name__.removeprefix("fibrillar_steps_")
            rules = Path(steps.r.__file__)  # the paper's step loop has a key of its own; its rules copy has not
            described = rules.read_text().partition("\n")[0].removeprefix(build.KERNELS_LINE).strip()
            self.engines.append(
                {
                    "key": key,
                    "kernels": described,
                    "python": kwargs.get("python", False),
                    "paper": kwargs.get("paper", False),
                    "new_in_process": key not in known,
                    "cached": build.is_cached(steps),
                }
            )
            return steps

        driver.engine_steps = engine_steps

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(self, item, nextitem):
        self.compiles.take()
        self.engines = []
        wall, cpu, children = time.perf_counter(), time.process_time(), _children_cpu()
        yield
        compiled = self.compiles.take()
        record = {
            "test": item.nodeid,
            "worker": self.worker,
            "wall": time.perf_counter() - wall,
            "cpu": time.process_time() - cpu,
            "children_cpu": _children_cpu() - children,  # subprocesses it waited for (fibrillar, mypy, pip, ...)
            "compile_wall": sum(c[1] for c in compiled),
            "compile_cpu": sum(c[2] for c in compiled),
            "compiled": [{"function": c[0], "wall": c[1], "cpu": c[2]} for c in compiled],
            "engines": self.engines,
            "load": os.getloadavg()[0],
        }
        self.out.write(json.dumps(record) + "\n")
        self.out.flush()

    def pytest_sessionfinish(self, session):
        usage = resource.getrusage(resource.RUSAGE_SELF)
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        total = {
            "worker": self.worker,
            "totals": True,
            "cpu": usage.ru_utime + usage.ru_stime,
            "children_cpu": children.ru_utime + children.ru_stime,
            "load": os.getloadavg(),
        }
        self.out.write(json.dumps(total) + "\n")
        self.out.close()


def summarise(folder: Path) -> None:
    tests, totals = [], []
    for path in sorted(folder.glob("*.jsonl")):
        for line in path.read_text().splitlines():
            row = json.loads(line)
            (totals if row.get("totals") else tests).append(row)
    print(f"{len(tests)} tests; wall {sum(t['wall'] for t in tests):.0f} s, CPU {sum(t['cpu'] for t in tests):.0f} s")
    compile_cpu = sum(t["compile_cpu"] for t in tests)
    print(f"numba compiling: CPU {compile_cpu:.0f} s, wall {sum(t['compile_wall'] for t in tests):.0f} s")
    for t in totals:
        print(f"  worker {t['worker']}: process CPU {t['cpu']:.0f} s, children {t['children_cpu']:.0f} s")
    users = defaultdict(set)  # key -> the tests that bound it
    kernels = {}
    for t in tests:
        for e in t["engines"]:
            users[e["key"]].add(t["test"])
            kernels[e["key"]] = (e["kernels"], e["python"], e["paper"])
    compiled = defaultdict(list)  # key -> [(worker, test, CPU s)]: its step loop's compilations
    for t in tests:
        for c in t["compiled"]:
            module, _, function = c["function"].rpartition(".")
            if module.startswith("fibrillar_steps_") and function == "run_steps":
                compiled[module.removeprefix("fibrillar_steps_")].append((t["worker"], t["test"], c["cpu"]))
    print(f"\n{len(users)} bound engines, {sum(map(len, compiled.values()))} compilations of one")
    for key, bound in users.items():
        described, python, paper = kernels[key]
        flags = ("rules as Python; " if python else "") + ("paper's scheme; " if paper else "")
        done = (
            "; ".join(f"{cpu:.1f} s CPU by {worker} in {test}" for worker, test, cpu in compiled[key]) or "not compiled"
        )
        print(f"{key}: {flags}bound by {len(bound)} tests; {done}\n    {described}")
    functions = defaultdict(lambda: [0, 0.0])
    for t in tests:
        for c in t["compiled"]:
            functions[c["function"]][0] += 1
            functions[c["function"]][1] += c["cpu"]
    print("\noutermost compilations by function (count, CPU s), the 25 costliest")
    for name, (n, cpu) in sorted(functions.items(), key=lambda kv: -kv[1][1])[:25]:
        print(f"  {cpu:7.1f} {n:4d} {name}")
    print(f"subprocesses' CPU: {sum(t['children_cpu'] for t in tests):.0f} s")
    print("\nthe 40 slowest tests (wall, CPU, subprocesses' CPU, compile CPU, load)")
    for t in sorted(tests, key=lambda t: -t["wall"])[:40]:
        print(
            f"  {t['wall']:6.1f} {t['cpu']:6.1f} {t['children_cpu']:6.1f} {t['compile_cpu']:6.1f} {t['load']:5.1f} "
            f"{t['worker']} {t['test']}"
        )
    by_file = defaultdict(lambda: [0.0, 0.0, 0.0, 0.0])
    for t in tests:
        f = by_file[t["test"].split("::")[0]]
        f[0] += t["wall"]
        f[1] += t["cpu"]
        f[2] += t["children_cpu"]
        f[3] += t["compile_cpu"]
    print("\nby file (wall, CPU, subprocesses' CPU, compile CPU)")
    for name, (w, c, s, k) in sorted(by_file.items(), key=lambda kv: -kv[1][1] - kv[1][2])[:30]:
        print(f"  {w:6.1f} {c:6.1f} {s:6.1f} {k:6.1f} {name}")


if __name__ == "__main__":
    summarise(Path(sys.argv[1]))
