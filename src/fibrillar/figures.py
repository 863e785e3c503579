"""Figures. Fig. 3 of the paper: adhesion envelopes in (F_t, F_n) space."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from fibrillar.physics.path import Phase

if TYPE_CHECKING:
    from fibrillar.physics.laws import TipContactLaw

NANO = 1e9  # N -> nN for axes


def envelope_figure(
    laws: list[TipContactLaw], max_compression: float = 60e-9, peel_angle: float = 0.0, title: str | None = None
) -> Figure:
    """The hold region of each law, tangential force across, normal force up (tensile < 0).

    Each region is cut at ``max_compression`` (N) on its open compressive side;
    a law that depends on the shaft's peel angle is drawn at ``peel_angle`` (rad).
    """
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange"]
    for k, law in enumerate(laws):
        colour = colours[k % len(colours)]
        b = law.boundary(peel_angle=peel_angle, max_compression=max_compression, points=1200)
        t, n = b.tangential * NANO, b.normal * NANO
        ax.fill(t, n, color=colour, alpha=0.15, lw=0)
        edge = n.copy()
        edge[~b.real] = float("nan")  # the cut is not a limit: leave it undrawn
        ax.plot(t, edge, color=colour, lw=2, label=f"{law.name} ({type(law).__name__})")
        for label, normal, tangential in law.landmarks():
            ax.plot(tangential * NANO, normal * NANO, "o", color=colour)
            size = abs(normal if normal else tangential) * NANO
            ax.annotate(
                f"{label} = {size:.1f} nN",
                (tangential * NANO, normal * NANO),
                textcoords="offset points",
                xytext=(6, 6),
                color=colour,
            )
    ax.axhline(0, color="0.6", lw=0.8)
    ax.axvline(0, color="0.6", lw=0.8)
    ax.set_xlabel("tangential force $F_t$ (nN)")
    ax.set_ylabel("normal force $F_n$ (nN), compressive > 0, tensile < 0")
    ax.set_title(title or "Tip adhesion envelopes (Table 1 values; cf. Gillies & Fearing 2014, Fig. 3)")
    fig.text(
        0.99,
        0.01,
        f"shaft peel angle {math.degrees(peel_angle):.0f} deg where a law uses it",
        ha="right",
        fontsize=8,
        color="0.4",
    )
    ax.legend(loc="upper center")
    ax.grid(alpha=0.3)
    return fig


def supported_formats() -> set[str]:
    """File suffixes matplotlib can write (png, pdf, svg, ...)."""
    return set(Figure().canvas.get_supported_filetypes())


def save(fig: Figure, path: str | Path) -> Path:
    """Write a figure, creating the folder; the file appears whole or not at all."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        fig.savefig(tmp, dpi=150, format=path.suffix.lstrip(".").lower() or "png")
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def ldp_figure(result) -> Figure:
    """A load-drag-pull trace in force space and in time space, maximum adhesion starred (cf. Fig. 5).

    Normal force is plotted compressive > 0, tensile < 0, as in the paper; the
    star is at (shear at maximum adhesion, -maximum adhesion).
    """
    # fixed margins, not layout="constrained": the constrained layout measures every label in a draw of its own
    # before the real one, which was 40 % of the figure's time and 0.15 s of every fibrillar run (docs/
    # performance.md, "Start-up"); these leave room for tick labels of up to six characters ("-1,500")
    width, height = 11.0, 4.6
    fig = Figure(figsize=(width, height))
    force_ax, time_ax = fig.subplots(1, 2, width_ratios=(1, 1.4))
    fig.subplots_adjust(left=0.75 / width, right=1 - 0.15 / width, bottom=0.55 / height, top=1 - 0.55 / height,
                        wspace=0.17)  # fmt: skip
    draw_ldp(force_ax, time_ax, result)
    sc = result.summary["scene"]
    numerics = sc["numerics"]
    fig.suptitle(
        f"{sc['array']['count']} fibres, {sc['tip']['law']} tips, theta0 = {sc['array']['angle_deg']:g} deg, "
        f"{sc['surface']['kind']} surface, step {numerics['step'] * 1e9:g} nm ({numerics['scheme']} scheme)"
    )
    return fig


def draw_ldp(force_ax, time_ax, result) -> None:
    """A run's trace on two axes: force space (shear across, normal up) and time space."""
    t = result.trace
    summary = result.summary
    micro = 1e6
    colours = {Phase.LOAD: "tab:blue", Phase.DRAG: "tab:green", Phase.UNLOAD: "tab:red"}
    for phase, colour in colours.items():
        rows = t.phase == phase
        if phase != Phase.LOAD:  # join each phase to the sample before it
            first = int(np.argmax(rows)) if rows.any() else None
            if first:
                rows[first - 1] = True
        force_ax.plot(t.shear_force[rows] * micro, t.normal_force[rows] * micro, color=colour, lw=1, label=str(phase))
    star_t, star_n = summary["shear_at_max_adhesion"] * micro, -summary["max_adhesion"] * micro
    star = dict(marker="*", ms=15, color="gold", mec="k", ls="none")
    force_ax.plot(star_t, star_n, **star, label=f"max adhesion {summary['max_adhesion'] * micro:.3g} uN")
    force_ax.set_xlabel("shear force (uN), > 0 resists the drag")
    force_ax.set_ylabel("normal force (uN), compressive > 0")
    force_ax.set_title("force space")
    force_ax.axhline(0, color="0.6", lw=0.8)
    force_ax.axvline(0, color="0.6", lw=0.8)
    force_ax.legend(fontsize=8)
    force_ax.grid(alpha=0.3)

    s = t.path_position * micro
    time_ax.plot(s, t.normal_force * micro, color="tab:blue", lw=1, label="normal")
    time_ax.plot(s, t.shear_force * micro, color="tab:orange", lw=1, label="shear")
    time_ax.plot(s, -t.peak_tension_in_step * micro, color="tab:blue", lw=0.5, alpha=0.4, label="peak tension in step")
    time_ax.plot(summary["path_position_at_max_adhesion"] * micro, star_n, **star)
    ends = t.path_position[np.flatnonzero(np.diff(t.phase))] * micro
    for x in ends:
        time_ax.axvline(x, color="0.5", ls="--", lw=0.8)
    time_ax.set_xlabel("path position (um): load | drag | unload")
    time_ax.set_ylabel("force (uN)")
    time_ax.set_title("time space")
    time_ax.axhline(0, color="0.6", lw=0.8)
    time_ax.legend(fontsize=8)
    time_ax.grid(alpha=0.3)
