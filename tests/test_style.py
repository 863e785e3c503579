"""What the README asks of contributors, checked with the tests: ruff's lint and its formatting, mypy's type
check of src/ and plugins/, and complete annotations on the public API."""

import ast
import importlib.util
import inspect
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUFF = shutil.which("ruff")
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]


@pytest.mark.parametrize("command", [["check"], ["format", "--check"]], ids=["ruff check", "ruff format --check"])
def test_ruff(command):
    assert RUFF is not None, "ruff is in the test extra: pip install -e '.[test]'"
    result = subprocess.run([RUFF, *command, "."], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy(request, tmp_path_factory):
    """mypy over src/ and plugins/ (the files and options of pyproject's [tool.mypy]), with its cache kept in
    pytest's (.pytest_cache/d/mypy: a rerun checks only what changed; a temporary folder without it)."""
    assert importlib.util.find_spec("mypy") is not None, "mypy is in the test extra: pip install -e '.[test]'"
    pytest_cache = getattr(request.config, "cache", None)
    cache = pytest_cache.mkdir("mypy") if pytest_cache is not None else tmp_path_factory.mktemp("mypy")
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(cache), "--no-error-summary", "--no-color-output"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    if result.returncode != 0:
        pytest.fail(f"mypy (pyproject's [tool.mypy]) finds:\n{result.stdout}{result.stderr}", pytrace=False)


#: the modules held to complete annotations: pyproject's mypy overrides that disallow untyped definitions
STRICT = [
    name
    for override in CONFIG["overrides"]
    if override.get("disallow_untyped_defs")
    for name in ([override["module"]] if isinstance(override["module"], str) else override["module"])
]
#: modules being retired (issue 14: the numpy engine), which mypy skips: fibrillar still exports from them
RETIRED = [
    name
    for override in CONFIG["overrides"]
    if override.get("follow_imports") == "skip"
    for name in ([override["module"]] if isinstance(override["module"], str) else override["module"])
]


def _source(module):
    """The file of a module named in STRICT (a package's ``__init__.py``; ``pkg.*`` gives every module under it)."""
    spec = importlib.util.find_spec(module.removesuffix(".*"))
    assert spec is not None and spec.origin is not None, f"pyproject's mypy overrides name {module}, not found"
    origin = Path(spec.origin)
    if module.endswith(".*"):
        return sorted(p for p in origin.parent.rglob("*.py") if p != origin)
    return [origin]


def _incomplete(path):
    """'file:line name (what is missing)' for each function or method in ``path`` without complete annotations
    (every parameter but a method's self or cls, and the return), as mypy's disallow_incomplete_defs sees it."""
    tree = ast.parse(path.read_text(), filename=str(path))
    methods = {id(f) for c in ast.walk(tree) if isinstance(c, ast.ClassDef) for f in c.body}
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        args = node.args
        params = [*args.posonlyargs, *args.args, *args.kwonlyargs]
        staticmethod = any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in node.decorator_list)
        if id(node) in methods and not staticmethod and params and params[0].annotation is None:
            params = params[1:]  # self, or cls
        params += [a for a in (args.vararg, args.kwarg) if a is not None]
        missing = [a.arg for a in params if a.annotation is None]
        if node.returns is None:
            missing.append("return")
        if missing:
            where = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
            out.append(f"{where}:{node.lineno} {node.name} ({', '.join(missing)})")
    return out


def test_public_api_is_annotated():
    """Every function and method of the public modules has complete annotations: the modules that define what
    fibrillar exports, and the base classes a plugin implements (the list: pyproject's mypy overrides)."""
    import fibrillar

    objects = [getattr(fibrillar, name) for name in fibrillar.__all__]
    exported = {obj.__module__ for obj in objects if inspect.isclass(obj) or inspect.isroutine(obj)}
    unlisted = sorted(exported - set(STRICT) - set(RETIRED))
    assert not unlisted, f"fibrillar exports names from modules that pyproject's mypy overrides leave out: {unlisted}"
    files = [path for module in STRICT for path in _source(module)]
    incomplete = [entry for path in files for entry in _incomplete(path)]
    assert not incomplete, f"{len(incomplete)} functions lack complete annotations, the first:\n" + "\n".join(
        incomplete[:20]
    )
