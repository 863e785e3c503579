"""A warm scene run under ``perf``, with the compiled engine's functions named in its report.

    perf record -F 4999 -o perf.data python benchmarks/perfmap.py examples/fig5-jkr.toml --repeat 10
    perf report -i perf.data --sort sym --stdio | head -40

numba's machine code lives in anonymous memory, so perf shows it as ``[JIT]`` addresses. This script runs the
scene once (the engine loads from its cache), reads the object code numba keeps of the bound ``run_steps`` in
its ``.nbc`` cache file (it holds every rule the step loop inlines or calls), lists its symbols with ``nm``,
finds where the object was loaded from the runtime address of ``run_steps``'s cpython wrapper, and writes
``/tmp/perf-<pid>.map`` (the file perf reads to name JIT code); then it runs the scene ``--repeat`` times.
Needs ``nm`` (binutils). docs/performance.md, "Start-up", has what it showed for fig5-jkr.
"""

from __future__ import annotations

import argparse
import os
import struct
import subprocess
import sys
import time
import tomllib
from pathlib import Path


def object_code(nbc: Path) -> bytes:
    """The ELF object inside a numba cache file (a pickle holding it as one bytes object)."""
    raw = nbc.read_bytes()
    at = raw.find(b"\x7fELF")
    if at < 0:
        raise SystemExit(f"{nbc}: no object code in it")
    if raw[at - 5 : at - 4] == b"B":  # pickle BINBYTES: a 4-byte length
        size = struct.unpack("<I", raw[at - 4 : at])[0]
    elif raw[at - 9 : at - 8] == b"\x8e":  # BINBYTES8
        size = struct.unpack("<Q", raw[at - 8 : at])[0]
    else:
        raise SystemExit(f"{nbc}: cannot read the object code's length")
    return raw[at : at + size]


def symbols(obj: Path, demangle: bool) -> list[tuple[int, int, str]]:
    """(offset, size, name) of the object's functions."""
    argv = ["nm", "--defined-only", "-S", *(["-C"] if demangle else []), str(obj)]
    found = []
    for line in subprocess.run(argv, capture_output=True, text=True, check=True).stdout.splitlines():
        parts = line.split(" ", 3)
        if len(parts) == 4 and parts[2] in ("T", "t", "W", "w"):
            found.append((int(parts[0], 16), int(parts[1], 16), parts[3]))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--repeat", type=int, default=10)
    args = parser.parse_args()

    from fibrillar.engine.compiled import build
    from fibrillar.engine.select import simulate
    from fibrillar.scene.files import scene_from_dict

    scene = scene_from_dict(tomllib.loads(Path(args.scene).read_text()))
    simulate(scene)  # the engine, compiled or loaded from its cache
    steps = list(build._BOUND.values())[-1]
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        # every compiled function of the step loop's and the rules' copies: each is its own code library (the
        # step loop calls the fibres' loop through its address, so no one library holds every rule)
        for module in (steps, steps.r):
            cache = Path(module.__file__).parent / "__pycache__"
            for name, f in vars(module).items():
                if not getattr(f, "overloads", None) or getattr(f, "__module__", None) != module.__name__:
                    continue
                for cres in f.overloads.values():
                    for nbc in cache.glob(f"{Path(module.__file__).stem}.{name}-*.nbc"):
                        obj = Path(f"/tmp/fibrillar-perfmap-{os.getpid()}.o")
                        obj.write_bytes(object_code(nbc))
                        wrapper = cres.fndesc.llvm_cpython_wrapper_name
                        found = [off for off, _, sym in symbols(obj, demangle=False) if sym == wrapper]
                        if found:
                            base = cres.library.get_pointer_to_function(wrapper) - found[0]
                            for off, size, sym in symbols(obj, demangle=True):
                                fh.write(f"{base + off:x} {size:x} {sym.split('[abi')[0]}\n")
                        obj.unlink()
    started = time.process_time()
    for _ in range(args.repeat):
        simulate(scene)
    each = (time.process_time() - started) / max(args.repeat, 1)
    print(f"{args.repeat} runs, {each:.3f} s of CPU each", file=sys.stderr)


if __name__ == "__main__":
    main()
