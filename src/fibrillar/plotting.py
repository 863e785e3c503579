"""A run's ``ldp.png`` drawn by a second process, started as the command starts, so that importing matplotlib
and drawing overlap the run instead of following it (``fibrillar run``; docs/performance.md, "Start-up").

matplotlib's import (0.3-0.4 s of CPU) and the figure (0.2 s) were a third of a warm ``fibrillar run`` of
fig5-jkr. The console script starts ``python -c "...serve()"`` before it imports the command
(:func:`start_early`; else :class:`Plotter` starts it before the run simulates): the child imports matplotlib
and the figure code on the machine's other core and then waits for the run's trace on its stdin.
:meth:`Plotter.start` sends it the trace and the summary (pickled) with the file to write, and the run writes
its other files while the child draws; :meth:`Plotter.finish` waits for the child (:meth:`Plotter.draw` does
both): the child
draws the same figure as :func:`fibrillar.figures.ldp_figure` and writes it with :func:`fibrillar.figures.save`
(atomically) into the run's folder, before the folder is committed. If the child cannot (it failed to start,
crashed, or said anything but ``ok``), the figure is drawn here, in the parent, as before: a run's folder never
lacks its figure for it. The child ignores Ctrl-C (it runs in a session of its own; the parent ends it) and
exits at once when its stdin closes with nothing on it (the run failed or was interrupted). Only the console
script does this (``cli.FIGURE_PROCESS``, set by ``cli.entry``): ``cli.main`` called in a process that goes on
(tests, scripts) draws the figure itself, as matplotlib, once imported there, costs it only the drawing.
"""

from __future__ import annotations

import logging
import os
import pickle
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

from fibrillar.outdir import hold_helper, release_helper

logger = logging.getLogger("fibrillar")

#: the trace columns the figure draws (figures.draw_ldp)
COLUMNS = ("phase", "shear_force", "normal_force", "path_position", "peak_tension_in_step")

#: what the child runs: without the cyclic collector, which would scan matplotlib's objects over and over as it
#: is imported (the child draws one figure and ends: fibrillar.console says what that costs a start-up)
_CHILD = "import gc; gc.disable(); from fibrillar.plotting import serve; serve()"

#: the longest the parent waits for the child's figure, s, before drawing it itself
TIMEOUT = 300.0


def serve() -> None:
    """The child: import the figure code, read (summary, trace columns, path) from stdin, draw, write, say ok."""
    from types import SimpleNamespace

    from fibrillar.figures import ldp_figure, save  # matplotlib: imported while the parent simulates

    data = sys.stdin.buffer.read()
    if not data:  # the run ended without a trace: nothing to draw
        return
    summary, columns, path = pickle.loads(data)
    result = SimpleNamespace(summary=summary, trace=SimpleNamespace(**columns))
    if not Path(path).parent.is_dir():  # the run's folder is gone (the run was stopped): make nothing again
        sys.exit(1)
    save(ldp_figure(result), Path(path))
    sys.stdout.write("ok\n")
    sys.stdout.flush()
    # the parent waits for this process's end: skip the teardown of matplotlib's and numpy's modules (0.1-0.2 s)
    os._exit(0)


#: a child started by :func:`start_early`, for the first :class:`Plotter` to take
_early: subprocess.Popen[bytes] | None = None


def _spawn() -> subprocess.Popen[bytes] | None:
    """A new child, listed as a helper (ended before the run's folder is removed); None if it cannot start."""
    try:
        child = subprocess.Popen(
            [sys.executable, "-c", _CHILD],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            start_new_session=True,  # no Ctrl-C from the terminal: the parent ends it
        )
    except OSError as exc:  # no second process: the parent draws the figure itself
        logger.debug("fibrillar: cannot start the figure's process (%s); drawing it in this one", exc)
        return None
    hold_helper(child.pid)  # a Ctrl-C or SIGTERM ends it before the run's folder is removed (outdir)
    return child


def start_early() -> None:
    """Start the child now, before the command has imported anything (``fibrillar.console``, for a ``fibrillar
    run`` that draws its figure): its import of matplotlib then overlaps this process's own imports, not the
    simulation's two threads. The first :class:`Plotter` takes it; if none does (the scene is refused), it
    ends when this process does, its stdin closed with nothing on it."""
    global _early
    if _early is None:
        _early = _spawn()


class Plotter:
    """The child process that draws one run's ``ldp.png`` (see the module's docstring). Use it as a context
    manager, or call :meth:`close`: the child never outlives the run."""

    def __init__(self) -> None:
        self._child: subprocess.Popen[bytes] | None = None
        self._talk: threading.Thread | None = None  # the thread that hands the child its figure (start)
        self._job: tuple[Any, Path] | None = None  # what start() was given
        self._reply: tuple[bytes, bytes] = (b"", b"")  # the child's stdout and stderr
        global _early
        early, _early = _early, None
        if early is not None and early.poll() is None:  # started early and still waiting: this run's
            self._child = early
        else:
            if early is not None:  # it ended (it could not import matplotlib?): reaped, and a new one tried
                early.wait()
                release_helper(early.pid)
            self._child = _spawn()

    def start(self, result: Any, path: Path) -> None:
        """Hand ``result``'s ldp.png, to be written to ``path``, to the child, and return at once: it draws while
        the run writes its other files (:meth:`finish` waits for it). The child is spoken to by a thread of this
        process (``communicate``, which waits on the pipes without the GIL), so a child still importing matplotlib
        does not hold the run up."""
        self._job = (result, path)
        child = self._child
        if child is None:
            return
        trace = result.trace
        payload = pickle.dumps(
            (result.summary, {name: getattr(trace, name) for name in COLUMNS}, str(path)),
            protocol=pickle.HIGHEST_PROTOCOL,
        )

        def talk() -> None:
            try:
                self._reply = child.communicate(payload, timeout=TIMEOUT)
            except (OSError, ValueError, subprocess.TimeoutExpired) as exc:  # ValueError: close() ended it first
                _end(child)
                self._reply = (b"", str(exc).encode())

        self._talk = threading.Thread(target=talk, name="fibrillar-figure", daemon=True)
        self._talk.start()

    def finish(self) -> Path:
        """The figure :meth:`start` handed over, written: by the child, or here if the child could not."""
        if self._job is None:
            raise RuntimeError("Plotter.finish() before start()")
        result, path = self._job
        child, talk = self._child, self._talk
        self._child = self._talk = None  # drawn, or failed and ended (anything raised before this leaves it to close())
        if child is not None and talk is not None:
            talk.join()
            out, err = self._reply
            release_helper(child.pid)
            if child.returncode == 0 and out == b"ok\n" and path.is_file():
                return path
            logger.debug("fibrillar: the figure's process failed (%s); drawing it in this one", err.decode()[-2000:])
        from fibrillar.figures import ldp_figure, save

        return save(ldp_figure(result), path)

    def draw(self, result: Any, path: Path) -> Path:
        """Write ``result``'s ldp.png to ``path``: by the child, or here if the child cannot (:meth:`start`, then
        :meth:`finish`)."""
        self.start(result, path)
        return self.finish()

    def close(self) -> None:
        """End the child if it has not drawn (the run stopped before its figure, or while the child drew it)."""
        child, talk = self._child, self._talk
        self._child = self._talk = None
        if child is None:
            return
        if talk is None:
            _end(child)
            return
        child.kill()  # the thread is speaking to it: the child ended, and the thread with it
        talk.join()
        child.wait()
        release_helper(child.pid)

    def __enter__(self) -> Plotter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _end(child: subprocess.Popen[bytes]) -> None:
    """Stop ``child`` (closing its stdin first: it exits at once if it is waiting) and reap it."""
    try:
        child.communicate(b"", timeout=0.5)
    except (OSError, ValueError, subprocess.TimeoutExpired):
        child.kill()
        child.communicate()
    release_helper(child.pid)
