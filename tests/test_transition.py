"""One writer of a fibre's mode: ``rules.transition`` changes it and records its event, and nothing else in
the compiled engine writes the mode column (issue 14, item 1)."""

import ast
from pathlib import Path

import numpy as np

from fibrillar.engine.compiled import rules as r

COMPILED = Path(__file__).resolve().parents[1] / "src" / "fibrillar" / "engine" / "compiled"
#: the function (module, name) allowed to write the mode column
WRITER = ("rules.py", "transition")


def _is_mode(node: ast.AST | None) -> bool:
    return (isinstance(node, ast.Name) and node.id == "MODE") or (
        isinstance(node, ast.Attribute) and node.attr == "MODE"
    )


def _names_mode(index: ast.AST) -> bool:
    """True if a subscript's index selects the mode column (``MODE``, ``r.MODE``, ``rules.MODE``, or a slice
    bounded by it); a mode merely read inside the index (``modes[k, int(S[i, MODE])]``) is not a write of it."""
    parts = index.elts if isinstance(index, ast.Tuple) else [index]
    for part in parts:
        if isinstance(part, ast.Slice):
            bounds = [b for b in (part.lower, part.upper) if b is not None]
            if any(_is_mode(n) for b in bounds for n in ast.walk(b)):
                return True
        elif _is_mode(part):
            return True
    return False


def _targets(node: ast.AST):
    """Every subscript an assignment writes to, tuple targets unpacked."""
    if isinstance(node, ast.Assign):
        pending = list(node.targets)
    elif isinstance(node, ast.AugAssign | ast.AnnAssign):
        pending = [node.target]
    else:
        return
    while pending:
        t = pending.pop()
        if isinstance(t, ast.Tuple | ast.List):
            pending.extend(t.elts)
        elif isinstance(t, ast.Starred):
            pending.append(t.value)
        elif isinstance(t, ast.Subscript):
            yield t


def mode_writes(source: str, filename: str) -> list[str]:
    """Where ``source`` assigns to a subscript whose index names the mode column, outside the one writer:
    ``file:line in function``."""
    found = []

    def visit(node, function):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            function = node.name
        for target in _targets(node):
            if _names_mode(target.slice) and (filename, function) != WRITER:
                found.append(f"{filename}:{target.lineno} in {function}")
        for child in ast.iter_child_nodes(node):
            visit(child, function)

    visit(ast.parse(source), "<module>")
    return found


def test_only_transition_writes_a_mode():
    files = sorted(COMPILED.glob("*.py"))
    assert any(f.name == "rules.py" for f in files)
    found = [w for f in files for w in mode_writes(f.read_text(), f.name)]
    assert not found, f"the mode column is written outside rules.transition: {found}"


def test_the_check_finds_every_form_of_write():
    """The check above sees the forms a mode could be written in (so that it can fail)."""
    source = """
def rule(S, i):
    S[i, MODE] = 1.0
def driver(trial, off):
    trial[off, r.MODE], trial[off, r.PASSIVE] = r.NONE, 1.0
def bump(S):
    S[:, rules.MODE] += 1
def count(modes, S, k, i):
    modes[k, int(S[i, MODE])] += 1
    S[i, U:MODE + 1] = 0.0
def transition(S, i):
    S[i, MODE] = 2.0
"""
    expected = ["3 in rule", "5 in driver", "7 in bump", "10 in count"]
    assert mode_writes(source, "driver.py") == [f"driver.py:{w}" for w in [*expected, "12 in transition"]]
    assert mode_writes(source, "rules.py") == [f"rules.py:{w}" for w in expected]


def test_transition_reads_before_from_the_state_and_records_the_event():
    S = np.zeros((3, len(r.STATE_COLUMNS)))
    S[1, r.MODE] = r.SLIDING
    C = np.zeros(len(r.CONSTANTS))
    ev = np.zeros((4, len(r.EVENT_COLUMNS)))
    cnt = np.zeros(r.N_COUNTERS, dtype=np.int64)
    r.transition(S, C, ev, cnt, 1, 2e-6, r.DETACHING, r.ADHESION_LIMIT, 1.0, 2.0, 3.0, 4.0, 0.0, 0.0)
    assert S[1, r.MODE] == r.DETACHING and cnt[r.N_EV] == 1
    row = ev[0]
    assert (row[r.E_FIBRE], row[r.E_BEFORE], row[r.E_AFTER], row[r.E_CAUSE]) == (
        1, r.SLIDING, r.DETACHING, r.ADHESION_LIMIT,
    )  # fmt: skip
    assert (row[r.E_S], row[r.E_TX], row[r.E_FY]) == (2e-6, 1.0, 4.0)


def test_set_aside_frees_a_fibre_through_transition():
    S = np.zeros((2, len(r.STATE_COLUMNS)))
    S[0, r.MODE] = r.STABLE
    C = np.zeros(len(r.CONSTANTS))
    ev = np.zeros((4, len(r.EVENT_COLUMNS)))
    cnt = np.zeros(r.N_COUNTERS, dtype=np.int64)
    for i in range(2):
        r.set_aside(S, C, ev, cnt, i, 0.0)
    assert (S[:, r.MODE] == r.NONE).all() and (S[:, r.PASSIVE] == 1.0).all()
    assert cnt[r.N_EV] == 1 and ev[0, r.E_BEFORE] == r.STABLE and ev[0, r.E_AFTER] == r.NONE
