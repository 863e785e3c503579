"""Self-affine random roughness: spectra, Fourier synthesis, and measures of a profile (docs/model.md 5.1).

Conventions (Jacobs, Junge & Pastewka 2017, Surf. Topogr.: Metrol. Prop. 5: 013001, which
SurfaceTopography also follows): a line profile h(x) of length L has the 1-D power spectrum
``C1(q) = |h~(q)|^2 / L`` with ``h~(q) = int h(x) exp(-i q x) dx``, so that

    h_rms^2 = (1/pi) int_0^inf C1(q) dq,     h'_rms^2 = (1/pi) int_0^inf q^2 C1(q) dq;

an isotropic map of area A has ``C2(q) = |h~(q)|^2 / A`` with ``h_rms^2 = (1/2pi) int_0^inf q C2(q) dq``,
and a line cut through it has ``C1(q_x) = (1/2pi) int C2(sqrt(q_x^2 + q_y^2)) dq_y`` (docs/model.md 5.1).

Synthesis is by random phases with fixed amplitudes: ``h(x) = sum_k c_k cos(q_k x + phi_k)``, ``c_k``
from the target spectrum and ``phi_k`` uniform, drawn from the caller's ``numpy.random.Generator``. So
every realisation has exactly the asked spectrum, rms height and rms slope over its periodic domain,
and realisations differ only in where the features are.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np
from numpy.typing import NDArray

#: qx rows of the 2-D spectrum handled at once (bounds the memory of a 2-D synthesis)
CHUNK = 256


def spectrum_shape(q: NDArray, hurst: float, long_cutoff: float, short_cutoff: float, dimensions: int = 1) -> NDArray:
    """The spectrum divided by its prefactor: 1 below q_r = 2 pi / long_cutoff (the roll-off),
    ``(q / q_r)^-(d + 2H)`` up to q_s = 2 pi / short_cutoff, 0 above (and at q = 0: zero mean)."""
    q = np.asarray(q, dtype=float)
    q_r, q_s = 2 * math.pi / long_cutoff, 2 * math.pi / short_cutoff
    shape = np.where(q < q_r, 1.0, (np.maximum(q, q_r) / q_r) ** (-(dimensions + 2 * hurst)))
    return np.where((q > 0) & (q <= q_s * (1 + 1e-12)), shape, 0.0)


def _slope_factor(q: NDArray, spacing: float) -> NDArray:
    """(2 sin(q e / 2) / e)^2: what a forward difference over the spacing e makes of q^2."""
    return (2 * np.sin(q * spacing / 2) / spacing) ** 2


def synthesise_line(
    count: int,
    spacing: float,
    hurst: float,
    long_cutoff: float,
    short_cutoff: float,
    rng: np.random.Generator,
    rms_height: float | None = None,
    rms_slope: float | None = None,
) -> tuple[NDArray, float]:
    """A periodic line profile of ``count`` (even) samples ``spacing`` apart, and its spectrum's prefactor C0 (m^3).

    Scaled so that its rms height, or the rms of its segments' slopes (across the wrap too), is exactly
    the one asked (one of the two)."""
    if count % 2 or count < 4:
        raise ValueError(f"count must be even and at least 4, got {count}")
    length = count * spacing
    k = np.arange(1, count // 2)  # the Nyquist mode is left out: its amplitude would depend on its phase
    q = 2 * math.pi * k / length
    shape = spectrum_shape(q, hurst, long_cutoff, short_cutoff)
    # c_k^2 / 2 = 2 C1(q_k) / L (Parseval with dq = 2 pi / L); unit prefactor first, scaled below
    c = 2 * np.sqrt(shape / length)
    phase = rng.uniform(0.0, 2 * math.pi, k.size)
    scale = _scale(c**2 / 2, _slope_factor(q, spacing) * c**2 / 2, rms_height, rms_slope)
    coeffs = np.zeros(count // 2 + 1, dtype=complex)
    coeffs[1 : count // 2] = count * scale * c * np.exp(1j * phase) / 2
    return np.fft.irfft(coeffs, count), scale**2


def _scale(power: NDArray, slope_power: NDArray, rms_height: float | None, rms_slope: float | None) -> float:
    if (rms_height is None) == (rms_slope is None):
        raise ValueError("give exactly one of rms_height and rms_slope")
    total = float(np.sum(power)) if rms_height is not None else float(np.sum(slope_power))
    if not total > 0:
        raise ValueError("the spectrum holds no mode between the cut-offs on this domain")
    return (rms_height if rms_height is not None else cast(float, rms_slope)) / math.sqrt(total)


def synthesise_lines_2d(
    count: int,
    spacing: float,
    width: float,
    ys: NDArray,
    hurst: float,
    long_cutoff: float,
    short_cutoff: float,
    rng: np.random.Generator,
    rms_height: float | None = None,
    rms_slope: float | None = None,
) -> tuple[NDArray, float]:
    """Lines y = ys (each ``count`` samples ``spacing`` apart in x) of one isotropic, doubly periodic map
    ``count * spacing`` by ``width``, and its 2-D spectrum's prefactor K (m^4).

    The map is ``sum c cos(q_x x + q_y y + phi)`` over the half plane of modes with |q| <= q_s, never
    formed whole: the modes are summed over q_y at the lines' y (:func:`sum_over_qy`: by FFT for evenly
    spaced lines), CHUNK rows of q_x at a time, with the phases drawn in one fixed order, so the lines are
    the same, to rounding, whichever are asked for. ``rms_slope`` is that of the lines' segments along x
    (the drag's direction; the gradient's rms is sqrt(2) times it)."""
    if count % 2 or count < 4:
        raise ValueError(f"count must be even and at least 4, got {count}")
    ys = np.atleast_1d(np.asarray(ys, dtype=float))
    length = count * spacing
    q_s = 2 * math.pi / short_cutoff
    i_max = min(int(q_s * length / (2 * math.pi)), count // 2 - 1)
    j_max = int(q_s * width / (2 * math.pi))
    qx_all = 2 * math.pi * np.arange(i_max + 1) / length
    qy = 2 * math.pi * np.arange(-j_max, j_max + 1) / width
    half = np.zeros((ys.size, count // 2 + 1), dtype=complex)  # sum over q_y, per line and q_x
    power = slope_power = 0.0
    for start in range(0, i_max + 1, CHUNK):
        qx = qx_all[start : start + CHUNK]
        q = np.hypot(qx[:, None], qy[None, :])
        shape = spectrum_shape(q, hurst, long_cutoff, short_cutoff, dimensions=2)
        if start == 0:  # the half plane: q_x > 0, or q_x = 0 and q_y > 0
            shape[0, qy <= 0] = 0.0
        c2 = 4 * shape / (length * width)  # c^2 / 2 = 2 C2(q) / A
        phase = rng.uniform(0.0, 2 * math.pi, q.shape)
        power += float(np.sum(c2 / 2))
        slope_power += float(np.sum(_slope_factor(qx, spacing)[:, None] * c2 / 2))
        amplitude = np.sqrt(c2) * np.exp(1j * phase)
        half[:, start : start + qx.size] = sum_over_qy(amplitude, j_max, width, ys).T
    scale = _scale(np.array([power]), np.array([slope_power]), rms_height, rms_slope)
    coeffs = half * (count * scale / 2)
    coeffs[:, 0] = count * scale * half[:, 0].real  # Re sum e^{i q.r}: the q_x = 0 column enters once
    return np.fft.irfft(coeffs, count, axis=1), scale**2


def sum_over_qy(amplitude: NDArray, j_max: int, width: float, ys: NDArray, fft: bool | None = None) -> NDArray:
    """``S[k, r] = sum_m amplitude[k, m] exp(i q_m ys[r])`` with q_m = 2 pi m / width, m = -j_max .. j_max
    (the columns): a chunk of the 2-D map's modes summed over q_y at the lines' y.

    Evenly spaced lines (y_r = y_0 + r p, as a pad's rows; ``fft`` None: wherever they are, to 1e-9 of p)
    by the chirp z-transform (Bluestein 1970; docs/model.md 5.1): with z = exp(2 pi i p / width),
    ``m r = (m^2 + r^2 - (r - m)^2) / 2`` turns the sum into a convolution, ``S_r = z^(r^2/2) sum_m
    (b_m z^(m^2/2)) z^(-(r - m)^2/2)`` with ``b_m = amplitude_m exp(i q_m y_0)``, done by FFTs of
    length >= 2 j_max + rows: O(modes log modes) per q_x, where the direct sum is O(modes x rows). Other
    lines (or ``fft`` False) by the direct sum, CHUNK lines at a time. The two agree to ~1e-12 of the
    heights' scale (``tests/test_rough.py``): the chirp's phases, pi p m^2 / width, are ~1e6 rad."""
    ys = np.asarray(ys, dtype=float)
    m = np.arange(-j_max, j_max + 1, dtype=float)
    rows = ys.size
    pitch = (ys[-1] - ys[0]) / (rows - 1) if rows > 1 else 0.0
    even = rows > 2 and pitch > 0 and np.all(np.abs(ys - (ys[0] + pitch * np.arange(rows))) <= 1e-9 * pitch)
    if fft is None:
        fft = bool(even)
    elif fft and not even:
        raise ValueError("the FFT sum needs evenly spaced lines")
    if not fft:
        out = np.empty((amplitude.shape[0], rows), dtype=complex)
        for r0 in range(0, rows, CHUNK):
            part = slice(r0, r0 + CHUNK)
            out[:, part] = amplitude @ np.exp(1j * np.outer(2 * math.pi * m / width, ys[part]))
        return out
    half_turn = math.pi * pitch / width  # z^(k^2 / 2) = exp(i half_turn k^2)
    size = _fast_length(2 * j_max + rows)
    u = np.zeros((amplitude.shape[0], size), dtype=complex)
    u[:, : m.size] = amplitude * np.exp(1j * (2 * math.pi * m * ys[0] / width + half_turn * m**2))
    k = np.arange(size, dtype=float) - j_max  # g[s] = z^(-(s - j_max)^2 / 2): k = r - m from -j_max up
    g = np.exp(-1j * half_turn * k**2)
    conv = np.fft.ifft(np.fft.fft(u, axis=1) * np.fft.fft(g)[None, :], axis=1)
    r = np.arange(rows, dtype=float)
    return conv[:, 2 * j_max : 2 * j_max + rows] * np.exp(1j * half_turn * r**2)[None, :]


def _fast_length(n: int) -> int:
    """The smallest 2^a 3^b 5^c >= n (numpy's FFT is fastest on such lengths)."""
    best = 1 << max(n - 1, 0).bit_length()
    f5 = 1
    while f5 < best:
        f3 = f5
        while f3 < best:
            f2 = f3
            while f2 < n:
                f2 *= 2
            best = min(best, f2)
            f3 *= 3
        f5 *= 5
    return best


def line_from_2d_prefactor(q: NDArray, prefactor: float, hurst: float, long_cutoff: float, short_cutoff: float):
    """C1(q_x) of a line cut through an isotropic map with C2 = prefactor * spectrum_shape(d = 2), by
    quadrature of ``(1/2pi) int C2(sqrt(q_x^2 + q_y^2)) dq_y`` (docs/model.md 5.1)."""
    q = np.atleast_1d(np.asarray(q, dtype=float))
    q_s = 2 * math.pi / short_cutoff
    out = np.zeros_like(q)
    for n, qx in enumerate(q):
        if qx >= q_s:
            continue
        top = math.sqrt(q_s**2 - qx**2)
        # substitute q_y = top * t^2 (dense near q_y = 0, where the roll-off corner may sit)
        t = np.linspace(0.0, 1.0, 20001)
        qy = top * t**2
        f = spectrum_shape(np.hypot(qx, qy), hurst, long_cutoff, short_cutoff, dimensions=2) * 2 * top * t
        out[n] = 2 * float(np.sum((f[1:] + f[:-1]) / 2 * np.diff(t))) * prefactor / (2 * math.pi)
    return out


def power_law_line_prefactor(hurst: float) -> float:
    """For C2 = K q^-(2 + 2H) without cut-offs, C1 = K * this * q^-(1 + 2H):
    Gamma(H + 1/2) / (2 sqrt(pi) Gamma(H + 1)) (docs/model.md 5.1)."""
    return math.gamma(hurst + 0.5) / (2 * math.sqrt(math.pi) * math.gamma(hurst + 1))


# -- measures of a sampled profile ------------------------------------------------------


def rms_height(y: NDArray) -> float:
    """sqrt(mean((h - mean h)^2)): Rq."""
    y = np.asarray(y, dtype=float)
    return float(np.sqrt(np.mean((y - y.mean()) ** 2)))


def rms_slope(y: NDArray, spacing: float, periodic: bool = False) -> float:
    """The rms of the segments' slopes (the wrap's too if periodic): Rdq of the linear interpolant."""
    y = np.asarray(y, dtype=float)
    d = np.diff(np.append(y, y[0]) if periodic else y) / spacing
    return float(np.sqrt(np.mean(d**2)))


def steepest_slope(y: NDArray, spacing: float, periodic: bool = False) -> float:
    """max |segment slope|."""
    y = np.asarray(y, dtype=float)
    return float(np.max(np.abs(np.diff(np.append(y, y[0]) if periodic else y)))) / spacing


def periodogram(y: NDArray, spacing: float, window: bool = False) -> tuple[NDArray, NDArray]:
    """(q, C1(q)) for q = 2 pi k / L, k >= 1: ``C1 = e^2 |sum h_j e^{-i q x_j}|^2 / L`` (module docstring).

    ``window``: a Hann window first (for a non-periodic, measured profile), its power restored."""
    y = np.asarray(y, dtype=float)
    y = y - y.mean()
    n = y.size
    if window:
        w = np.hanning(n)
        y = y * w / math.sqrt(np.mean(w**2))
    coeffs = np.fft.rfft(y)[1:]
    q = 2 * math.pi * np.arange(1, coeffs.size + 1) / (n * spacing)
    return q, spacing**2 * np.abs(coeffs) ** 2 / (n * spacing)


def fit_hurst(q: NDArray, c: NDArray, q_min: float, q_max: float, bins_per_decade: int = 10) -> tuple[float, float]:
    """(H, log10 prefactor at q = 1) of a least-squares line through log C1 against log q between
    q_min and q_max, the periodogram first averaged in logarithmic bins (so each decade weighs alike):
    C1 ~ q^-(1 + 2H)."""
    q, c = np.asarray(q), np.asarray(c)
    keep = (q >= q_min) & (q <= q_max) & (c > 0)
    if keep.sum() < 3:
        return math.nan, math.nan
    lq, lc = np.log10(q[keep]), c[keep]
    edges = np.arange(lq.min(), lq.max() + 1.0 / bins_per_decade, 1.0 / bins_per_decade)
    which = np.clip(np.digitize(lq, edges) - 1, 0, max(edges.size - 1, 0))
    xs, ys = [], []
    for b in np.unique(which):
        sel = which == b
        xs.append(np.log10(np.mean(q[keep][sel])))
        ys.append(np.log10(np.mean(lc[sel])))
    if len(xs) < 2:
        return math.nan, math.nan
    slope, intercept = np.polyfit(xs, ys, 1)
    return float(-(slope + 1) / 2), float(intercept)
