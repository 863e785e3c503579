"""docs/extending.md quotes the example plugin: every line of its Python snippets in the sections on the law
(2, 3 and 4) is a line of examples/plugins/fibrillar-flatpunch, so the walkthrough cannot drift from code that
runs (tests/test_example_plugin.py runs it)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "extending.md").read_text()
SOURCE = (
    ROOT / "examples" / "plugins" / "fibrillar-flatpunch" / "src" / "fibrillar_flatpunch" / "__init__.py"
).read_text()


def snippets(first: str, last: str) -> list[str]:
    part = DOC[DOC.index(first) : DOC.index(last)]
    return re.findall(r"```python\n(.*?)```", part, flags=re.S)


def assert_quoted(blocks: list[str], source: str, what: str) -> None:
    """Every line of the snippets ``blocks`` (but ``...``) is a line of ``source``."""
    lines = {line.strip() for line in source.splitlines()}
    for block in blocks:
        for line in block.splitlines():
            text = line.strip()
            if text and text != "...":
                assert text in lines, f"extending.md quotes a line {what} does not have: {text!r}"


def test_the_law_sections_quote_the_example_plugin():
    blocks = snippets("## 2. The law class", "## 5. Installing and checking")
    assert len(blocks) >= 8
    assert_quoted(blocks, SOURCE, "the example plugin")


def test_the_walkthrough_has_no_numba_in_it():
    """A newcomer writes a law with no numba: neither the walkthrough's law nor the example plugin uses it."""
    law = DOC[DOC.index("## 2. The law class") : DOC.index("## 3. The parameter model")]
    assert "njit" not in law and "import numba" not in law
    assert "numba" not in SOURCE


WEAR = (ROOT / "examples" / "plugins" / "fibrillar-wear" / "src" / "fibrillar_wear" / "__init__.py").read_text()


def test_the_effect_section_quotes_the_example_effect():
    """Every line of the Python snippets of "Adding an effect" is a line of examples/plugins/fibrillar-wear."""
    blocks = snippets("# Adding an effect", "# Watching a run: observers")
    assert len(blocks) >= 4
    assert_quoted(blocks, WEAR, "the example effect")
    assert "numba" not in WEAR  # an effect is written with no numba, as a law is


SURFACES = (ROOT / "src" / "fibrillar" / "physics" / "surface.py").read_text()


def test_the_surface_section_quotes_the_bundled_sinusoid_which_has_no_numba_and_runs_compiled():
    """Every line of the surface's Python snippets in section 8 (but its check, which is the reader's own test) is
    a line of the bundled surfaces' module; that module has no numba in it, and the sinusoid it quotes compiles
    (its kernel is numba's) and runs on the compiled engine."""
    from fibrillar.engine.compiled.driver import kernels_of
    from fibrillar.physics.surface import Sinusoid, SinusoidParams

    blocks = [b for b in snippets("**Surface** (`fibrillar.Surface`)", "**LoadPath**") if "check_surface" not in b]
    assert len(blocks) >= 4
    assert_quoted(blocks, SURFACES, "the bundled surfaces")
    assert "import numba" not in SURFACES and "from numba" not in SURFACES and "njit" not in SURFACES
    surface = Sinusoid(SinusoidParams(amplitude=2e-6, wavelength=8e-6))
    kernel = surface.kernel()
    assert hasattr(kernel.height, "py_func") and kernel.height.py_func is Sinusoid.height  # compiled, from it
    parts = type("Parts", (), {"fibres": _fibres(), "law": _law(), "surface": surface})()
    assert kernels_of(parts)[2] is not None  # the engine takes the compiled kernel: no rules as Python


def _fibres():
    from fibrillar import FibreConfig, PseudoRigidFibre

    return PseudoRigidFibre([0.0], [20e-6], [20e-6], [1.2], FibreConfig())


def _law():
    from fibrillar_jkr import JKR

    return JKR.with_defaults()
