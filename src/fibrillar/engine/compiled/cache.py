"""What the compiled engine keeps on disk, and clearing it (``fibrillar cache``).

The compiled engine leaves a pair of bound copies of the rules (:mod:`fibrillar.engine.compiled.build`) in
``cache_dir()/engines`` per fibre model and scheme: one for the bundled laws on the bundled analytic surfaces (no
effects), one shared by every other part and every set of effects (:func:`fibrillar.engine.compiled.thunks.bind`),
and numba's machine code of them beside them (``__pycache__``, about 5 MB a copy); and each law's and surface's
thunks (:mod:`fibrillar.engine.compiled.thunks`), a small module and its machine code per part, in
``cache_dir()/thunks``. Where ``$NUMBA_CACHE_DIR`` is set, numba keeps that machine code there instead, in a
folder named after the copies' folder (:func:`machine_code_folders`), and it is listed and removed from there.
Only those files are listed or removed: never anything else in the folder, which a user may have pointed
anywhere (``$FIBRILLAR_CACHE_DIR``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from fibrillar.engine.compiled.build import KERNELS_LINE, cache_dir

#: a bound copy's module name: which template, and the combination's key
_COPY = re.compile(r"^fibrillar_(rules|steps)_([0-9a-f]{20})$")
#: a part's thunks' module name, and its key
_THUNKS = re.compile(r"^fibrillar_(thunks)_([0-9a-f]{20})$")
#: the first line of a thunks module starts with this, then names the part's functions
THUNKS_LINE = "# fibrillar thunks:"


@dataclass(frozen=True)
class CachedEngine:
    """One combination's files: its key, the kernels it binds, and whether numba's code of it is on disk."""

    key: str
    kernels: str
    files: tuple[Path, ...]
    compiled: bool

    @property
    def size(self) -> int:
        """Bytes on disk."""
        return sum(f.stat().st_size for f in self.files if f.exists())


def _key_of(path: Path, pattern: re.Pattern[str] = _COPY) -> str | None:
    """The key of a bound copy (or a thunks module: ``pattern``) or of numba's cache of one
    (``NAME.func-LINE.py311.nbi``)."""
    match = pattern.match(path.name.split(".")[0])
    return match.group(2) if match else None


def machine_code_folders(folder: Path) -> tuple[Path, ...]:
    """Where numba keeps the machine code of the modules in ``folder``: beside them (``__pycache__``), or, where
    ``$NUMBA_CACHE_DIR`` is set, in the folder numba's own locator names after ``folder`` in it (numba
    ``caching.UserProvidedCacheLocator``: the folder's name, then a SHA-1 of its absolute path)."""
    from numba.core import caching, config

    folders = [folder / "__pycache__"]
    chosen = getattr(config, "CACHE_DIR", "")  # numba.config's attributes are set from the environment at import
    if chosen:
        subpath = caching.UserProvidedCacheLocator.get_suitable_cache_subpath(str(folder / "module.py"))
        folders.append(Path(chosen) / subpath)
    return tuple(folders)


def _cached(folder: Path, pattern: re.Pattern[str], described: str, line: str) -> list[CachedEngine]:
    """Every module of ``pattern`` with files under ``folder`` (or its machine code where numba keeps it), by key;
    ``described``: the module that holds the description, whose line starting with ``line`` says what it binds."""
    if not folder.is_dir():
        return []
    files: dict[str, list[Path]] = {}
    for path in [*folder.iterdir(), *(p for code in machine_code_folders(folder) for p in code.glob("*"))]:
        key = _key_of(path, pattern)
        if key is not None and path.is_file():
            files.setdefault(key, []).append(path)
    found = []
    for key, paths in sorted(files.items()):
        source = folder / described.format(key=key)
        if not source.exists():  # the paper's scheme's step loop, whose rules' copy is the continuous scheme's
            source = folder / described.replace("rules", "steps").format(key=key)
        kernels = ""
        if source.exists():
            kernels = next((text[len(line) :].strip() for text in source.read_text().splitlines()
                            if text.startswith(line)), "")  # fmt: skip
        compiled = any(p.suffix == ".nbc" for p in paths)
        found.append(CachedEngine(key, kernels or "(kernels not recorded)", tuple(sorted(paths)), compiled))
    return found


def cached_engines(directory: Path | None = None) -> list[CachedEngine]:
    """Every bound copy of the rules with files under ``directory`` (default: the engine cache), by key."""
    return _cached((directory or cache_dir()) / "engines", _COPY, "fibrillar_rules_{key}.py", KERNELS_LINE)


def cached_thunks(directory: Path | None = None) -> list[CachedEngine]:
    """Every part's thunks with files under ``directory`` (default: the engine cache), by key."""
    return _cached((directory or cache_dir()) / "thunks", _THUNKS, "fibrillar_thunks_{key}.py", THUNKS_LINE)


def clear(directory: Path | None = None) -> tuple[int, int]:
    """Remove every bound copy's and every part's thunks' files; returns (modules, bytes) removed. A process
    running one of them keeps its machine code in memory; the next run of it compiles it again."""
    engines = cached_engines(directory) + cached_thunks(directory)
    removed = 0
    for engine in engines:
        removed += engine.size
        for path in engine.files:
            path.unlink(missing_ok=True)
    return len(engines), removed
