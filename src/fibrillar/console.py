"""The ``fibrillar`` console script's process, set up before numpy is imported (docs/performance.md, "Start-up").

Two things a process that imports numpy, numba and pydantic pays for nothing, and that only the process's owner
may change (so ``fibrillar.cli.main``, called in a test or a script, changes neither):

- **OpenBLAS's idle threads.** numpy's OpenBLAS (and scipy's, which numba imports) starts a thread per core that
  busy-waits for work for 2^28 cycles (about 0.1 s) before it sleeps, at import and after every BLAS call:
  0.1-0.2 s of CPU of each process, taken from the run's own threads and the figure's process on a 2-core
  machine. ``OPENBLAS_THREAD_TIMEOUT=4`` (OpenBLAS's smallest) makes them sleep at once; BLAS keeps its threads
  for the calls that use them (a self-affine surface's synthesis). Set only where the user has not set it; the
  processes this one starts (the figure's, a sweep's workers) inherit it.
- **The cyclic garbage collector during start-up.** Importing the packages and loading the engine's machine
  code makes about a million objects that live as long as the process, and the collector scans them again and
  again as they appear (318 collections, 0.12-0.15 s of a warm ``fibrillar run`` of fig5-jkr). It is off until
  :func:`started`, which moves everything made so far out of its reach (``gc.freeze``) and turns it on again;
  ``fibrillar run`` calls it as the run starts (its parts bound; the step loop's machine code is loaded from the
  cache at the first chunk, with the collector on), every other command before it begins.

And one thing only the console script knows this early: a ``fibrillar run`` that draws its figure starts the
figure's process now (``fibrillar.plotting.start_early``), so that its import of matplotlib overlaps this
process's imports rather than the run's two threads.
"""

from __future__ import annotations

import gc
import os
import sys

#: OpenBLAS's idle threads sleep after 2^4 cycles, not 2^28 (its own range is 4 to 30)
BLAS_THREAD_TIMEOUT = "4"

_held = False  # the collector was turned off by entry() and not yet turned on by started()


def entry() -> None:
    """The console script: the process set up as the module's docstring says, then :func:`fibrillar.cli.entry`."""
    global _held
    os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", BLAS_THREAD_TIMEOUT)
    if gc.isenabled():
        gc.disable()
        _held = True
    if _draws_a_figure(sys.argv[1:]):
        from fibrillar.plotting import start_early

        start_early()
    from fibrillar.cli import entry as run

    run()


def _draws_a_figure(args: list[str]) -> bool:
    """``fibrillar [-v] [--debug] run ...`` without ``--no-plot`` or ``--help`` (the options before the command
    take no value, so the first word not an option is the command). A wrong guess costs only a process that
    imports matplotlib and ends."""
    command = next((a for a in args if not a.startswith("-")), None)
    return command == "run" and not {"--no-plot", "-h", "--help"} & set(args)


def started() -> None:
    """Start-up is over: the objects made so far are frozen out of the collector's scans and it is turned on
    again, if :func:`entry` turned it off (else nothing: a caller's own setting is kept)."""
    global _held
    if _held:
        _held = False
        gc.freeze()
        gc.enable()
