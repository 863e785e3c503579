"""The output folder of a run: checked before simulating, filled as a hidden sibling, swapped in whole.

What a reader of ``DIR`` can rely on (the README's "The output folder"):

- ``DIR`` holds one run, whole: the files of the previous run or those of the new one, never a mix.
  The run is written into a sibling ``.DIR.fibrillar-XXXXXXXX.tmp`` (same parent, so the same file
  system), every file and the folder are fsynced, ``run.json`` (each file's size and sha256, the
  fibrillar version) is written last, and the sibling is swapped with ``DIR`` in one
  ``renameat2(RENAME_EXCHANGE)``: a lookup of ``DIR/...`` resolves in the old run before the swap
  and in the new one after it. The old run, now under the sibling's name, is then deleted. Where
  the file system cannot exchange (``exchange_supported``), ``DIR`` is renamed aside and the new
  run renamed in: between those two renames ``DIR`` is absent, and a run killed there leaves both
  runs as hidden siblings, which the next run removes.
- A reader that opens files one by one can still straddle a swap (``summary.json`` of the old
  run, ``trace.csv`` of the new): :func:`verify` re-reads each file against ``run.json`` and says so
  (read again). While the run is written, ``DIR`` is untouched and the sibling has no ``run.json``.
  A reader holding the old folder open (as its working directory, say) sees its files vanish when
  the old run is deleted.
- ``DIR`` is checked before anything is simulated: its parent must be creatable and writable, an
  existing ``DIR`` must be a folder holding only what fibrillar writes (or nothing) unless
  ``overwrite``, and never the current folder or one that holds it.
- Temporary folders never outlive a failed run: they are removed on any exception, and, with
  :func:`cleanup_on_signals` (``fibrillar run``), on SIGINT, SIGTERM and SIGHUP. A run holds an
  ``flock`` on its sibling, so one left by a SIGKILL is recognised (its name, and no lock) and
  removed by the next run into ``DIR``; a live run's is left alone.

Permissions are those of ``mkdir`` and ``open`` under the process's umask, which is never changed
(it is process-global).
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import functools
import hashlib
import json
import os
import re
import secrets
import shutil
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

#: the manifest, written last
MANIFEST = "run.json"
#: what fibrillar writes into an output folder (a folder holding only these may be replaced)
RUN_FILES = frozenset({MANIFEST, "summary.json", "trace.csv", "events.npz", "events.jsonl", "ldp.png"})
#: temporary files of fibrillar 0.1.0, which wrote into the folder file by file
_EARLIER_TEMPORARY = re.compile(r"\.(summary\.json|trace\.csv|events\.jsonl|events\.npz|ldp\.png)(\..+)?\.tmp")
_CHUNK = 1 << 20
#: the signals after which ``fibrillar run`` cleans up (:func:`cleanup_on_signals`)
SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n))
#: folders being written, for that cleanup
_ACTIVE: list[RunFolder] = []
#: the process ids of helpers that write into an unpublished folder (fibrillar run's figure process,
#: fibrillar.plotting): cleanup_on_signals's handler kills and reaps them before it removes the folders, so that
#: none writes into (or makes again) a folder being removed. A helper is listed while it runs (hold_helper)
_HELPERS: list[int] = []


def hold_helper(pid: int) -> None:
    """List a helper process (_HELPERS) until :func:`release_helper`."""
    _HELPERS.append(pid)


def release_helper(pid: int) -> None:
    """The helper ``pid`` has ended (or will write nothing more)."""
    if pid in _HELPERS:
        _HELPERS.remove(pid)


class OutputError(Exception):
    """The output folder cannot take the run (``fibrillar run`` exits with status 2)."""


class IncompleteRun(ValueError):
    """A folder that is not a complete fibrillar run: no manifest, or a file that does not match it."""


# -- the manifest --------------------------------------------------------------------------------


def file_entry(path: Path, sync: bool = False) -> dict:
    """Size and sha256 of a file, read in chunks; ``sync``: fsync it first (its data on disk)."""
    digest = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        if sync:
            os.fsync(fh.fileno())
        while chunk := fh.read(_CHUNK):
            digest.update(chunk)
            size += len(chunk)
    return {"size": size, "sha256": digest.hexdigest()}


def write_manifest(folder: Path, version: str) -> dict:
    """fsync every file in ``folder`` and write ``run.json`` listing them (itself fsynced)."""
    files = {p.name: file_entry(p, sync=True) for p in sorted(folder.iterdir()) if p.name != MANIFEST}
    manifest = {"format": "fibrillar-run", "fibrillar": version, "files": files}
    with open(folder / MANIFEST, "x", encoding="utf-8") as fh:
        fh.write(json.dumps(manifest, indent=2) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
    return manifest


def verify(folder: str | Path) -> dict:
    """The manifest of a complete run in ``folder``; :class:`IncompleteRun` if any listed file is
    missing or differs in size or sha256 (the folder is partial, damaged, or changed while read)."""
    folder = Path(folder)
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise IncompleteRun(f"{folder}: no {MANIFEST}: not a complete fibrillar run") from None
    except (OSError, ValueError) as exc:
        raise IncompleteRun(f"{folder}: {MANIFEST} cannot be read: {exc}") from None
    if not (isinstance(manifest, dict) and manifest.get("format") == "fibrillar-run"):
        raise IncompleteRun(f"{folder}: {MANIFEST} is not a fibrillar run manifest")
    files = manifest.get("files")
    if not isinstance(files, dict):
        raise IncompleteRun(f"{folder}: {MANIFEST} lists no files")
    for name, expected in files.items():
        try:
            found = file_entry(folder / name)
        except OSError as exc:
            raise IncompleteRun(f"{folder}: {name}: {exc.strerror or exc}") from None
        for key in ("size", "sha256"):
            if found[key] != expected[key]:
                raise IncompleteRun(f"{folder}: {name}: {key} {found[key]} is not the {expected[key]} of {MANIFEST}")
    return manifest


# -- what is at the target -----------------------------------------------------------------------


def _foreign(folder: Path) -> list[str]:
    """Entries of ``folder`` that fibrillar did not write (sorted)."""
    return sorted(
        p.name
        for p in folder.iterdir()
        if not ((p.name in RUN_FILES or _EARLIER_TEMPORARY.fullmatch(p.name)) and p.is_file() and not p.is_symlink())
    )


def _listing(names: list[str], most: int = 3) -> str:
    shown = ", ".join(repr(n) for n in names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def _check_target(target: Path, shown: str, overwrite: bool, protect: Iterable[Path]) -> None:
    """Refuse a target that is not a folder, or holds what fibrillar did not write (unless ``overwrite``)."""

    def fail(reason: str) -> OutputError:
        return OutputError(f"cannot write results to '{shown}': {reason}")

    if not os.path.lexists(target):
        return
    if not target.is_dir():
        raise fail("it is a file, not a folder" if target.is_file() else "it is not a folder")
    try:
        foreign = _foreign(target)
    except OSError as exc:
        raise fail(f"it cannot be read: {exc.strerror or exc}") from None
    if foreign and not overwrite:
        raise fail(
            f"it exists and is not a fibrillar run (it holds {_listing(foreign)}); "
            "give another folder, or --overwrite to replace it and everything in it"
        )
    for path in protect:
        if target in path.parents:
            raise fail(f"it holds the scene file {str(path)!r}, which replacing it would delete")
    if not os.access(target, os.W_OK | os.X_OK):
        raise fail("its contents cannot be deleted (permission denied), so it cannot be replaced")


# -- the swap -----------------------------------------------------------------------------------

_RENAME_NOREPLACE, _RENAME_EXCHANGE = 1, 2
_AT_FDCWD = -100


@functools.cache
def _renameat2() -> Callable[..., int] | None:
    """libc's renameat2 (Linux, glibc >= 2.28), or None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def _rename2(source: Path, target: Path, flags: int) -> bool:
    """renameat2; False if this system or file system does not offer it, OSError for a real failure."""
    fn = _renameat2()
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(source), _AT_FDCWD, os.fsencode(target), flags) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(target))


def exchange_supported(folder: str | Path) -> bool:
    """True if two folders inside ``folder`` can be swapped atomically (RENAME_EXCHANGE)."""
    a, b = (Path(folder) / f".fibrillar-exchange-{secrets.token_hex(4)}.tmp" for _ in range(2))
    os.mkdir(a)
    try:
        os.mkdir(b)
        try:
            return _rename2(a, b, _RENAME_EXCHANGE)
        finally:
            os.rmdir(b)
    finally:
        os.rmdir(a)


def _swap(staging: Path, target: Path) -> Path | None:
    """Put ``staging`` at ``target``; return where the previous ``target`` now is (to delete), or None."""
    while True:
        if os.path.lexists(target):
            try:
                if _rename2(staging, target, _RENAME_EXCHANGE):
                    return staging  # the old run now has the staging folder's name
            except FileNotFoundError:
                continue  # gone meanwhile
            aside = _sibling(target, "old")
            os.rename(target, aside)  # from here to the next rename, target is absent
            try:
                os.rename(staging, target)
            except OSError:
                os.rename(aside, target)  # put the old run back
                raise
            return aside
        try:
            if not _rename2(staging, target, _RENAME_NOREPLACE):
                os.rename(staging, target)  # may replace an empty folder made meanwhile: nothing lost
            return None
        except FileExistsError:
            continue  # another run put one there meanwhile: exchange with it


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def _signals_held() -> Iterator[None]:
    """Delay SIGINT, SIGTERM and SIGHUP (delivered on leaving) so a swap is never cut in two."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


# -- temporary siblings ---------------------------------------------------------------------------


def _prefix(target: Path) -> str:
    return f".{target.name}.fibrillar-"


def _sibling(target: Path, tag: str = "", suffix: str = ".tmp") -> Path:
    return target.with_name(f"{_prefix(target)}{tag}{secrets.token_hex(4)}{suffix}")


def _leftovers(target: Path) -> list[Path]:
    """Temporary siblings of ``target`` that no live run holds (left by a SIGKILL or a power cut).

    A run makes its sibling as ``*.new``, locks it and only then renames it ``*.tmp``, so an
    unlocked ``*.tmp`` is never one being born; an unlocked ``*.new`` is stale once a minute old.
    """
    prefix, stale = _prefix(target), []
    try:
        candidates = [p for p in target.parent.iterdir() if p.name.startswith(prefix)]
    except OSError:
        return []
    for path in candidates:
        if path.suffix == ".new":
            try:
                if time.time() - path.lstat().st_mtime < 60:
                    continue
            except OSError:
                continue
        elif path.suffix != ".tmp":
            continue
        try:
            fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            stale.append(path)  # unlocked now: no run owns it (the lock goes with the descriptor)
        except OSError:
            pass  # a live run's
        finally:
            os.close(fd)
    return stale


def _remove(path: Path) -> None:
    """Delete a folder tree; what vanished meanwhile is fine, anything else is reported."""

    def onerror(
        function: Callable[..., Any], name: str, exc_info: tuple[type[BaseException], BaseException, Any]
    ) -> None:
        if not isinstance(exc_info[1], FileNotFoundError):
            print(f"fibrillar: could not remove {name}: {exc_info[1]}", file=sys.stderr)

    shutil.rmtree(path, onerror=onerror)


def _describe(exc: OSError, where: str) -> str:
    if exc.errno in (errno.EACCES, errno.EPERM):
        return f"cannot create a folder in '{where}': permission denied"
    if exc.errno == errno.EROFS:
        return f"cannot create a folder in '{where}': the file system is read-only"
    if exc.errno == errno.ENOENT:
        return f"cannot create a folder in '{where}': this file system does not allow it"
    return f"cannot create a folder in '{where}': {exc.strerror or exc}"


# -- the folder -----------------------------------------------------------------------------------


class RunFolder:
    """An output folder being written: checked and claimed on creation, published by :meth:`commit`.

    ::

        with RunFolder("results") as folder:     # OutputError now if "results" cannot take a run
            ...write files into folder.path...
            folder.commit()                       # results/ is now this run, whole
        # leaving the block without commit (an exception, Ctrl-C) removes everything it made

    ``overwrite`` allows replacing a folder that holds other things than a run; ``protect`` lists
    files that must not be inside a folder replaced (the scene file being run).
    """

    def __init__(self, target: str | os.PathLike, overwrite: bool = False, protect: Iterable[str | Path] = ()) -> None:
        shown = os.fspath(target)
        if shown == "":
            raise OutputError("cannot write results to '': an empty folder name; give one, e.g. -o results")
        self.shown = shown
        self.target = Path(os.path.realpath(shown))  # -o through a symbolic link writes where it points
        here = Path(os.path.realpath(os.getcwd()))
        if self.target == here or self.target in here.parents:
            which = "the current folder" if self.target == here else "a folder holding the current folder"
            raise self._fail(f"it is {which}; a run needs a folder of its own, e.g. -o results")
        if self.target.parent == self.target:
            raise self._fail("it is the root of the file system; a run needs a folder of its own")
        _check_target(self.target, shown, overwrite, [Path(os.path.realpath(p)) for p in protect])
        self.overwrite = overwrite
        self.published = False
        self._path: Path | None = None  # None until claimed
        self._old: Path | None = None
        self._fd = -1
        self._created: list[Path] = []
        _ACTIVE.append(self)
        try:
            self._created = self._make_parents()
            for stale in _leftovers(self.target):
                _remove(stale)
            self._claim()
        except BaseException:
            self.discard()
            raise

    def _fail(self, reason: str) -> OutputError:
        return OutputError(f"cannot write results to '{self.shown}': {reason}")

    def _make_parents(self) -> list[Path]:
        """Create the missing parents of the target (innermost last); the ones made, to undo."""
        missing = []
        parent = self.target.parent
        while not os.path.lexists(parent):
            missing.append(parent)
            parent = parent.parent
        if not parent.is_dir():
            raise self._fail(
                f"'{parent}' is a file, not a folder" if parent.is_file() else f"'{parent}' is not a folder"
            )
        created: list[Path] = []
        try:
            for folder in reversed(missing):
                try:
                    os.mkdir(folder)
                except OSError as exc:
                    raise self._fail(_describe(exc, str(folder.parent))) from None
                created.append(folder)
        except BaseException:
            for folder in reversed(created):
                os.rmdir(folder)
            raise
        return created

    def _claim(self) -> None:
        """Make the temporary sibling (0777 less the umask, as mkdir does), lock it, name it ``*.tmp``."""
        while True:
            born = _sibling(self.target, suffix=".new")
            try:
                os.mkdir(born)
                break
            except FileExistsError:
                continue
            except OSError as exc:
                raise self._fail(_describe(exc, str(self.target.parent))) from None
        self._path = born
        self._fd = os.open(born, os.O_RDONLY | os.O_DIRECTORY)
        fcntl.flock(self._fd, fcntl.LOCK_EX)
        os.rename(born, born.with_suffix(".tmp"))
        self._path = born.with_suffix(".tmp")

    @property
    def path(self) -> Path:
        """The folder to write into (the target, once published)."""
        if self._path is None:  # only while the constructor claims it
            raise OutputError(f"{self.shown}: the output folder is not claimed yet")
        return self._path

    def commit(self, version: str | None = None) -> dict[str, Any]:
        """Write the manifest and publish the folder: fsync files, manifest, folder; swap; fsync the parent.
        Returns the manifest."""
        if version is None:
            from fibrillar import __version__

            version = __version__
        manifest = write_manifest(self.path, version)
        _fsync_dir(self.path)
        _check_target(self.target, self.shown, self.overwrite, ())  # something else may have moved in
        with _signals_held():
            self._old = _swap(self.path, self.target)
            self.published = True
            self._path = self.target
        for folder in [self.target, *self._created]:  # the new names, and those of the parents it made
            _fsync_dir(folder.parent)
        self._drop_old()
        self._release()
        return manifest

    def discard(self) -> None:
        """Remove what this run made and did not publish (or, once published, the previous run)."""
        if self.published:
            self._drop_old()
        elif self._path is not None and os.path.isdir(self._path):
            _remove(self._path)
        self._release()
        if not self.published:
            self._remove_parents()
        if self in _ACTIVE:
            _ACTIVE.remove(self)

    def _drop_old(self) -> None:
        if self._old is not None:
            _remove(self._old)
            self._old = None

    def _release(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def _remove_parents(self) -> None:
        for folder in reversed(self._created):
            try:
                os.rmdir(folder)
            except OSError:
                break  # something else was put there meanwhile
        self._created = []

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.discard()


@contextmanager
def cleanup_on_signals() -> Iterator[None]:
    """While inside, SIGINT, SIGTERM and SIGHUP remove every unpublished :class:`RunFolder` and end
    the process at once (status 128 + the signal's number), as ``fibrillar run`` wants.

    The handler ends the process itself rather than raise: an exception thrown at an arbitrary
    point unwinds through library code (zipfile, numba) whose own cleanup may then fail and
    hide it. It runs between two Python bytecodes of the main thread; a swap in progress has
    the signals held (:func:`_signals_held`), so it sees the folder before or after, never between.
    """

    def handler(signum: int, frame: FrameType | None) -> None:
        for s in SIGNALS:  # a second Ctrl-C must not cut the cleanup short
            signal.signal(s, signal.SIG_IGN)
        for pid in list(_HELPERS):  # a process that writes into a folder ends before the folder goes
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except OSError:  # gone already
                pass
        published = any(folder.published for folder in _ACTIVE)
        for folder in list(_ACTIVE):
            folder.discard()
        what = "the run was already in place" if published else "its output folder is as it was"
        print(f"\nfibrillar: interrupted ({signal.Signals(signum).name}); {what}", file=sys.stderr, flush=True)
        os._exit(128 + signum)

    if threading.current_thread() is not threading.main_thread():  # only the main thread takes signals
        yield
        return
    previous = {s: signal.signal(s, handler) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
