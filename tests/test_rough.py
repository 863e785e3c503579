"""Self-affine random profiles (docs/model.md 5.1): their statistics, their spectrum, the 1-D/2-D relation,
and agreement with SurfaceTopography where it is installed."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from fibrillar import scene_from_dict
from fibrillar.physics import roughness as R
from fibrillar.scene.files import SceneError
from fibrillar.scene.rough import SelfAffine, SelfAffineParams, frame_span

SEEDS = range(20)


def _profile(seed, **keys):
    params = SelfAffineParams(seed=seed, length=keys.pop("length", 400e-6), **keys)
    surface = SelfAffine(params)
    return surface.line.x, surface.line.y, surface.line.spacing


def _window(x, y, lo, hi):
    keep = (x >= lo) & (x <= hi)
    return y[keep]


@pytest.mark.parametrize("asked", [{"rms_height": 1e-6}, {"rms_slope": 0.3}])
@pytest.mark.parametrize("hurst", [0.3, 0.8])
def test_ensemble_rms_within_two_percent(asked, hurst):
    """Over 20 realisations the rms height (or slope) of the part the fibres of a 250-fibre scene ride
    over (not the whole period, where it is exact by construction) is within 2 % of the one asked."""
    scene = scene_from_dict({"surface": {"kind": "self_affine", **asked, "hurst": hurst}})
    lo, hi = frame_span(scene)
    measured = []
    for seed in SEEDS:
        x, y, dx = _profile(seed, hurst=hurst, length=scene.surface.length, **asked)
        part = _window(x, y, lo, hi)
        measured.append(R.rms_height(part) if "rms_height" in asked else R.rms_slope(part, dx))
        # over the whole period it is the asked value to rounding
        whole = R.rms_height(y[:-1]) if "rms_height" in asked else R.rms_slope(y[:-1], dx, periodic=True)
        assert whole == pytest.approx(next(iter(asked.values())), rel=1e-12)
    target = next(iter(asked.values()))
    assert np.sqrt(np.mean(np.square(measured))) == pytest.approx(target, rel=0.02)


@pytest.mark.parametrize("hurst", [0.3, 0.5, 0.8, 0.95])
def test_fitted_hurst_within_003(hurst):
    """The spectrum's slope between the cut-offs gives H within 0.03: over the whole period, and averaged
    over 20 realisations from a Hann-windowed part of each (as one would fit a measured profile)."""
    lam_s, lam_r = 0.5e-6, 50e-6
    q_r, q_s = 2 * math.pi / lam_r, 2 * math.pi / lam_s
    spectra = []
    for seed in SEEDS:
        x, y, dx = _profile(seed, rms_height=1e-6, hurst=hurst, short_cutoff=lam_s, long_cutoff=lam_r)
        if seed == 0:
            h, _ = R.fit_hurst(*R.periodogram(y[:-1], dx), q_r, q_s)
            assert h == pytest.approx(hurst, abs=0.03)
        q, c = R.periodogram(y[: (y.size - 1) // 2], dx, window=True)
        spectra.append(c)
    h, _ = R.fit_hurst(q, np.mean(spectra, axis=0), 2 * q_r, q_s / 2)
    assert h == pytest.approx(hurst, abs=0.03)


def test_spectrum_normalisation():
    """h_rms^2 = (1/pi) int C1 dq, as a sum over the periodogram's q (dq = 2 pi / L); and the prefactor
    the synthesis reports is the periodogram's level below the roll-off."""
    rng = np.random.default_rng(3)
    y, c0 = R.synthesise_line(8192, 50e-9, 0.7, 20e-6, 0.4e-6, rng, rms_height=0.5e-6)
    q, c = R.periodogram(y, 50e-9)
    length = 8192 * 50e-9
    assert np.sum(c) * (2 * math.pi / length) / math.pi == pytest.approx(R.rms_height(y) ** 2, rel=1e-9)
    flat = q < 2 * math.pi / 20e-6
    assert np.allclose(c[flat], c0, rtol=1e-9)


def test_line_of_2d_map_has_the_1d_spectrum():
    """docs/model.md 5.1: a line cut through an isotropic map has C1(q_x) = (1/2 pi) int C2 dq_y. The lines'
    mean periodogram matches that quadrature of the map's own spectrum, and without cut-offs the power law's
    prefactor is Gamma(H + 1/2) / (2 sqrt(pi) Gamma(H + 1)) times the map's (not 1/pi, nor 1/(2 pi))."""
    hurst, lam_s, lam_r, dx = 0.7, 1e-6, 20e-6, 0.25e-6
    n, width = 512, 128e-6
    ys = np.arange(0, width, 1e-6)
    rng = np.random.default_rng(5)
    lines, k = R.synthesise_lines_2d(n, dx, width, ys, hurst, lam_r, lam_s, rng, rms_height=1e-6)
    # the map's rms height is every line's, on average
    assert np.sqrt(np.mean(lines**2)) == pytest.approx(1e-6, rel=0.03)
    q, c = R.periodogram(lines[0], dx)
    mean = np.mean([R.periodogram(line, dx)[1] for line in lines], axis=0)
    expected = R.line_from_2d_prefactor(q, k, hurst, lam_r, lam_s)
    band = (q > 2 * math.pi / lam_r) & (q < 0.7 * 2 * math.pi / lam_s)
    ratio = mean[band] / expected[band]
    assert np.mean(ratio) == pytest.approx(1.0, rel=0.05)
    # the closed form, where both cut-offs are far away
    qx = np.array([2 * math.pi / 1e-6])
    wide = R.line_from_2d_prefactor(qx, 1.0, hurst, 1e3, 1e-12)
    shape2 = R.spectrum_shape(qx, hurst, 1e3, 1e-12, dimensions=2)[0]
    closed = R.power_law_line_prefactor(hurst) * shape2 * qx[0]
    assert wide[0] == pytest.approx(closed, rel=2e-3)


def test_the_fft_sum_over_qy_is_the_direct_sum():
    """roughness.sum_over_qy by the chirp z-transform (evenly spaced lines, a pad's rows) gives the direct
    sum's lines to 1e-11 of their scale (docs/model.md 5.1), for any first line, pitch and count of rows,
    so a pad's lines are the realisation its seed gives, whichever way they are summed."""
    rng = np.random.default_rng(3)
    for j_max, width, y0, pitch, rows in ((40, 50e-6, 0.0, 3e-6, 3), (300, 400e-6, 7.3e-6, 2.9e-6, 97),
                                          (1200, 1e-3, 0.2e-6, 3e-6, 333)):  # fmt: skip
        amplitude = rng.normal(size=(5, 2 * j_max + 1)) + 1j * rng.normal(size=(5, 2 * j_max + 1))
        ys = y0 + pitch * np.arange(rows)
        direct = R.sum_over_qy(amplitude, j_max, width, ys, fft=False)
        fast = R.sum_over_qy(amplitude, j_max, width, ys, fft=True)
        assert np.max(np.abs(fast - direct)) <= 1e-11 * np.max(np.abs(direct))
    with pytest.raises(ValueError, match="evenly spaced"):
        R.sum_over_qy(amplitude, j_max, width, np.array([0.0, 1e-6, 3e-6]), fft=True)


def test_seed_defaults_to_the_scenes_and_fixes_the_realisation():
    a = scene_from_dict({"seed": 7, "surface": {"kind": "self_affine"}})
    b = scene_from_dict({"seed": 7, "surface": {"kind": "self_affine", "seed": 8}})
    assert a.surface.seed == 7 and b.surface.seed == 8
    ya, yb = SelfAffine(a.surface).line.y, SelfAffine(b.surface).line.y
    assert not np.array_equal(ya, yb)
    assert np.array_equal(
        ya, SelfAffine(scene_from_dict({"seed": 7, "surface": {"kind": "self_affine"}}).surface).line.y
    )
    # the default length covers the path
    lo, hi = frame_span(a)
    assert hi - lo <= a.surface.length


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"rms_height": 1e-6, "rms_slope": 0.2}, "not both"),
        ({"short_cutoff": 60e-6}, "must exceed short_cutoff"),
        ({"spacing": 0.2e-6}, "at most short_cutoff / 4"),
        ({"rms_height": 9e-6}, "rms_height: with indentation .* reaches the backing"),
        ({"rms_slope": 1.5, "short_cutoff": 2e-6, "long_cutoff": 2e-3, "hurst": 0.95}, "rms_slope: with indentation"),
        ({"hurst": 1.0}, "less than 1"),
    ],
)
def test_bad_self_affine_scenes_are_refused(table, message):
    with pytest.raises(SceneError, match=message):
        scene_from_dict({"surface": {"kind": "self_affine", **table}})


def test_surfacetopography_agrees():
    """Rq, Rdq and power_spectrum_from_profile of SurfaceTopography (the test extra) on our profiles."""
    with warnings.catch_warnings():  # NuMPI warns that mpi4py is missing; SurfaceTopography calls its own deprecated Rq
        warnings.simplefilter("ignore", ImportWarning)
        warnings.simplefilter("ignore", DeprecationWarning)
        st = pytest.importorskip(
            "SurfaceTopography", reason="SurfaceTopography is not installed (pip install -e '.[topography]')"
        )
        _agree(st)


def _agree(st):
    for hurst in (0.4, 0.8):
        x, y, dx = _profile(2, rms_height=1e-6, hurst=hurst)
        period = y[:-1]
        topo = st.UniformLineScan(period, period.size * dx, periodic=True)
        assert topo.rms_height_from_profile() == pytest.approx(R.rms_height(period), rel=1e-9)
        assert topo.rms_slope_from_profile() == pytest.approx(R.rms_slope(period, dx, periodic=True), rel=1e-9)
        q_st, c_st = topo.power_spectrum_from_profile(resampling_method=None)
        q, c = R.periodogram(period, dx)
        q_st, c_st = np.asarray(q_st)[1 : q.size + 1], np.asarray(c_st)[1 : q.size + 1]
        q, c = q[: q_st.size], c[: q_st.size]  # it leaves out the Nyquist wavenumber, which we do not fill
        assert np.allclose(q_st, q, rtol=1e-12)
        keep = c > 1e-6 * c.max()
        assert np.allclose(c_st[keep], c[keep], rtol=1e-6)
        # and its fit of the binned spectrum gives our H
        q_b, c_b = topo.power_spectrum_from_profile()
        q_b, c_b = np.ma.filled(q_b, np.nan), np.ma.filled(c_b, np.nan)
        ok = np.isfinite(q_b) & np.isfinite(c_b)
        h, _ = R.fit_hurst(q_b[ok], c_b[ok], 2 * math.pi / 50e-6 * 2, 2 * math.pi / 0.5e-6 / 2)
        assert h == pytest.approx(hurst, abs=0.03)


def test_surface_command_writes_and_prints(tmp_path, capsys):
    """fibrillar surface: profile.csv, surface.png, surface.json, and the measures printed."""
    import json
    from pathlib import Path

    from fibrillar.cli import main

    root = Path(__file__).resolve().parents[1]
    out = tmp_path / "look"
    assert main(["surface", str(root / "examples" / "self-affine-jkr.toml"), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "rms height" in printed and "fitted H" in printed and "atan(1/mu) = 78.69 deg" in printed
    stats = json.loads((out / "surface.json").read_text())
    assert stats["whole_rms_height"] == pytest.approx(1e-6, rel=1e-9)
    assert stats["fitted_hurst"] == pytest.approx(0.8, abs=0.03)
    profile = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    assert profile.shape[1] == 2 and profile.shape[0] > 1000
    assert (out / "surface.png").stat().st_size > 10_000
    assert (out / "run.json").exists()


def test_look_at_surface_from_python():
    from pathlib import Path

    from fibrillar import load_scene
    from fibrillar.surface_report import look_at_surface

    root = Path(__file__).resolve().parents[1]
    look = look_at_surface(load_scene(root / "examples" / "measured-profile.toml"))
    assert look.stats["kind"] == "measured" and not look.periodic
    assert 0.25e-6 < look.stats["rms_height"] < 0.35e-6
    assert look.stats["fitted_hurst"] == pytest.approx(0.7, abs=0.1)  # a 500 um trace of a H = 0.7 profile
    assert look.stats["bound_slope_limit_deg"] is None  # Kendall tips: the bound holds on any surface


@pytest.mark.parametrize("name", ["self-affine-jkr.toml", "measured-profile.toml"])
def test_examples_run(name, tmp_path):
    """The rough-surface examples run on the compiled engine within the event budget. (The self-affine
    example has one slide with nowhere to hold, diagnostics.slid_off = 1, docs/model.md 9.5: counted, and
    left to the engine's bound handling.)"""
    from pathlib import Path

    from fibrillar import load_scene, simulate

    root = Path(__file__).resolve().parents[1]
    result = simulate(load_scene(root / "examples" / name))
    assert result.summary["engine"] == "compiled"
    assert result.summary["max_adhesion"] > 0
    assert result.summary["diagnostics"]["event_budget_hits"] == 0
    assert result.summary["diagnostics"]["slid_off"] <= 1
