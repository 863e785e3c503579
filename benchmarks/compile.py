"""What the compiled engine's compilation costs a user: fresh processes, empty caches.

    python benchmarks/compile.py               # fig5-jkr, fig5-kendall, sinusoid-kendall, self-affine-jkr,
                                               # measured-profile, the paper's scheme, two new effects, fig5-jkr
    python benchmarks/compile.py --functions   # and where the first compilation's time goes, per function
    python benchmarks/compile.py --llvm        # and LLVM's part of it, per compiled function
    python benchmarks/compile.py --ir          # and the IR LLVM optimises and generates code for, per library

Each run is a new Python process that imports fibrillar and simulates three fibres of an example,
with ``FIBRILLAR_CACHE_DIR`` (the bound engines) and ``NUMBA_CACHE_DIR`` (numba's cache of every
other compiled function: the kernels, the shared parts of the engine) in a new temporary directory,
shared by the runs: the first compiles everything, each later one what it does not find on disk (the
bundled laws on the analytic surfaces share one copy of the rules; every other part one copy that calls it through
function pointers, where a new part compiles only its thunks: engine/compiled/thunks.py), the last finds
everything on disk. Prints wall and CPU
time (user + system of the child process), in seconds.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_RUN = """
import json, os, sys, tomllib
from fibrillar import scene_from_dict, simulate
data = tomllib.loads(open(sys.argv[1]).read())
data.setdefault("array", {})["count"] = 3
for table, values in json.loads(sys.argv[2] if len(sys.argv) > 2 else "{}").items():  # the row's changes
    data.setdefault(table, {}).update(values)
simulate(scene_from_dict(data, base_dir=os.path.dirname(sys.argv[1])))  # a measured profile's file: beside it
"""

#: a scene with an effect no process has compiled before: a module written afresh (named by argv[2]) holding an
#: effect that counts its fibre's transitions, registered as a plugin's would be
_EFFECT = """
import importlib, sys, tempfile, tomllib
from pathlib import Path
from fibrillar.engine.select import Simulator
from fibrillar.plugins.registry import Entry, build_registry
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import scene_from_dict

MODULE = '''
from typing import NamedTuple
from fibrillar import Effect, scalar
class Constants(NamedTuple):
    step: float
class Counting(Effect):
    name = "counting"
    Constants = Constants
    state = {"count": 0.0}
    def constants(self):
        return Constants(1.0)
    @scalar
    def on_transition(c, state, before, after, cause):
        state[0] += c.step
'''
folder = Path(tempfile.mkdtemp())
(folder / f"{sys.argv[2]}.py").write_text(MODULE)
sys.path.insert(0, str(folder))
registry = build_registry()
registry.effects["counting"] = Entry("counting", importlib.import_module(sys.argv[2]).Counting, "x", "x 1")
data = tomllib.loads(open(sys.argv[1]).read())
data.setdefault("array", {})["count"] = 3
data["effects"] = {"counting": {}}
engine = Simulator(assemble(scene_from_dict(data, registry=registry), registry))
assert engine.name == "compiled", engine.name
engine.run()
"""

_FUNCTIONS = """
import sys, time, tomllib
from numba.core import event
from fibrillar import scene_from_dict, simulate

own, count, stack = {}, {}, []


class Listener(event.Listener):
    # numba:compile events nest (a function compiles its callees): each function's own time
    def on_start(self, ev):
        stack.append([ev.data["dispatcher"].py_func.__qualname__, time.process_time(), 0.0])

    def on_end(self, ev):
        name, t0, inner = stack.pop()
        spent = time.process_time() - t0
        own[name] = own.get(name, 0.0) + spent - inner
        count[name] = count.get(name, 0) + 1
        if stack:
            stack[-1][2] += spent


data = tomllib.loads(open(sys.argv[1]).read())
data.setdefault("array", {})["count"] = 3
with event.install_listener("numba:compile", Listener()):
    simulate(scene_from_dict(data))
print(f"{sum(own.values()):.1f} s CPU in numba:compile, {len(own)} functions; the largest (own time, compilations):")
for name, spent in sorted(own.items(), key=lambda kv: -kv[1])[:15]:
    print(f"    {spent:6.2f} s  x{count[name]}  {name}")
"""


_LLVM = """
import sys, time, tomllib
from collections import defaultdict
import numba.core.codegen as cg
from fibrillar import scene_from_dict, simulate

# LLVM's share of a first compilation: numba links the machine code of everything a compiled function calls into
# that function's own module, then optimises and generates code for the whole module; per code library
spent = defaultdict(lambda: [0.0, 0.0])
optimise, finalise = cg.CPUCodeLibrary._optimize_final_module, cg.JITCodeLibrary._finalize_specific


def timed(index, original):
    def run(self, *args):
        t = time.process_time()
        original(self, *args)
        spent[self.name][index] += time.process_time() - t
    return run


cg.CPUCodeLibrary._optimize_final_module = timed(0, optimise)
cg.JITCodeLibrary._finalize_specific = timed(1, finalise)
data = tomllib.loads(open(sys.argv[1]).read())
data.setdefault("array", {})["count"] = 3
t0 = time.process_time()
simulate(scene_from_dict(data))
o, f = (sum(v[j] for v in spent.values()) for j in (0, 1))
print(f"{time.process_time() - t0:.1f} s CPU; LLVM: {o:.1f} s optimising linked modules, {f:.1f} s generating code")
for name, (a, b) in sorted(spent.items(), key=lambda kv: -sum(kv[1]))[:10]:
    print(f"    {a:6.2f} + {b:6.2f} s  {name}")
"""


_IR = """
import sys, tomllib
from collections import defaultdict
import numba.core.codegen as cg
from fibrillar import scene_from_dict, simulate

# the size of what LLVM optimises and generates machine code for in a first compilation: the instructions of
# each code library's final module (its own functions and the linked copies of all it calls), counted after
# optimisation; deterministic, unlike a time on a shared machine
count = defaultdict(int)
optimise = cg.CPUCodeLibrary._optimize_final_module


def counted(self):
    optimise(self)
    count[self.name] += sum(
        1 for f in self._final_module.functions if not f.is_declaration for b in f.blocks for _ in b.instructions
    )


cg.CPUCodeLibrary._optimize_final_module = counted
data = tomllib.loads(open(sys.argv[1]).read())
data.setdefault("array", {})["count"] = 3
simulate(scene_from_dict(data))
print(f"{sum(count.values())} IR instructions optimised and generated, {len(count)} code libraries; the largest:")
for name, n in sorted(count.items(), key=lambda kv: -kv[1])[:10]:
    print(f"    {n:8d}  {name}")
"""


def child(script: str, scene: str, env: dict, *more: str) -> tuple[float, float, str]:
    """(wall, CPU, stdout) of a new process running ``script`` on ``scene`` (and the arguments ``more``)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    command = [sys.executable, "-c", script, scene, *more]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--functions", action="store_true", help="time each compiled function of the first run")
    parser.add_argument("--llvm", action="store_true", help="LLVM's time in the first run, per compiled function")
    parser.add_argument("--ir", action="store_true", help="the IR LLVM compiles in the first run, per code library")
    parser.add_argument("--only-profiles", action="store_true", help="skip the table: only --functions, --llvm, --ir")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="fibrillar-compile-") as tmp:
        env = {**os.environ, "FIBRILLAR_CACHE_DIR": os.path.join(tmp, "fibrillar"), "NUMBA_CACHE_DIR": tmp}
        if not args.only_profiles:
            print("| run | wall (s) | CPU (s) |")
            print("| --- | ---: | ---: |")
        paper = '{"numerics": {"scheme": "paper"}}'
        runs = [
            ("fig5-jkr, nothing cached", _RUN, "fig5-jkr.toml"),
            ("fig5-kendall, a second law", _RUN, "fig5-kendall.toml"),
            ("sinusoid-kendall, a second surface", _RUN, "sinusoid-kendall.toml"),
            ("self-affine-jkr, a sampled profile", _RUN, "self-affine-jkr.toml"),
            ("measured-profile, a second sampled profile", _RUN, "measured-profile.toml"),
            ("self-affine-jkr, the paper's scheme (its step loop)", _RUN, "self-affine-jkr.toml", paper),
            ("fig5-jkr with an effect (the engine of pointers, its thunk)", _EFFECT, "fig5-jkr.toml", "count_a"),
            ("fig5-jkr with another new effect (its thunk only)", _EFFECT, "fig5-jkr.toml", "count_b"),
            ("fig5-jkr again, all cached", _RUN, "fig5-jkr.toml"),
        ]
        for label, script, name, *more in [] if args.only_profiles else runs:
            wall, cpu, _ = child(script, str(ROOT / "examples" / name), env, *more)
            print(f"| {label} | {wall:.1f} | {cpu:.1f} |", flush=True)
    for wanted, script in ((args.functions, _FUNCTIONS), (args.llvm, _LLVM), (args.ir, _IR)):
        if wanted:  # each a first compilation of its own, every cache empty
            with tempfile.TemporaryDirectory(prefix="fibrillar-compile-") as tmp:
                env = {**os.environ, "FIBRILLAR_CACHE_DIR": os.path.join(tmp, "fibrillar"), "NUMBA_CACHE_DIR": tmp}
                print()
                print(child(script, str(ROOT / "examples" / "fig5-jkr.toml"), env)[2])


if __name__ == "__main__":
    main()
