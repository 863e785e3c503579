"""Watching a run: ``fibrillar animate SCENE -o run.gif`` and ``fibrillar snapshot SCENE --at 0.5``.

The frames are the engine's own array view (the ``fibrillar_array`` hook, :mod:`fibrillar.engine.view`):
each fibre's mode, tip and force at a step's end, drawn as a straight shaft from its root on the
backing to its tip (the pseudo-rigid body's shaft, docs/model.md section 2) over the surface where
the path has moved it (``LoadPath.offset``), coloured by mode. Tips that changed mode since the
previous frame (from the ``fibrillar_events`` hook: every event, so a tip that peels and re-engages
between two frames is marked too) are ringed. Beneath, the array's force trace with a cursor at the
frame. The still is the paper's Fig. 4 for any scene.

The observers are passed to :func:`fibrillar.simulate` directly (``observers=[...]``), which is not
affected by the installed-observer lookup of ``engine/hooks.py`` (its ``OBSERVER_HOOKS`` leaves out
``fibrillar_array``, so an *installed* plugin that implements only that hook is not found; the lead
is fixing it on main); nothing here works around it.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import subprocess
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, cast

import numpy as np

from fibrillar.engine.select import simulate
from fibrillar.physics.modes import Mode
from fibrillar.physics.path import Phase
from fibrillar.plugins.hookspecs import hookimpl
from fibrillar.scene.assembly import assemble
from fibrillar.scene.files import dump_scene, scene_from_dict

if TYPE_CHECKING:
    from fibrillar.result import Result
    from fibrillar.scene.assembly import SceneParts

MICRO = 1e6
#: a colour per mode (fibrillar.physics.modes.Mode)
MODE_COLOURS = {
    Mode.NONE: "tab:blue",
    Mode.STABLE: "tab:red",
    Mode.SLIDING: "tab:orange",
    Mode.DETACHING: "tab:purple",
    Mode.SIDE: "tab:green",
}
MODE_LABELS = {Mode.NONE: "free", Mode.STABLE: "stable tip contact", Mode.SLIDING: "sliding",
               Mode.DETACHING: "detaching", Mode.SIDE: "side contact"}  # fmt: skip


class AnimateError(ValueError):
    """A request that cannot be drawn (exit status 2)."""


@dataclass
class Frames:
    """What a run gives the drawing: the trace, the frames' array views, the tips that changed mode in
    each frame, and the geometry (roots, surface, path)."""

    result: Result
    parts: SceneParts
    steps: np.ndarray  #: each frame's step
    positions: np.ndarray  #: and its path position, m
    views: list  #: each frame's array view (engine.view.ARRAY_DTYPE), the drawn fibres only
    changed: list  #: each frame's indices (into the drawn fibres) of tips that changed mode in it
    fibres: np.ndarray  #: the drawn fibres' indices in the array


class _Recorder:
    """An observer: the array view at the frames' steps, and which fibres had events between frames."""

    def __init__(self, steps: np.ndarray, fibres: np.ndarray, count: int):
        self.wanted = {int(s): i for i, s in enumerate(steps)}
        self.fibres = fibres
        self.views: list = [None] * len(steps)
        self.changed: list = [None] * len(steps)
        self.since = np.zeros(count, dtype=bool)

    @hookimpl
    def fibrillar_events(self, step, events):
        if len(events):
            self.since[events["fibre"]] = True

    @hookimpl
    def fibrillar_array(self, step, path_position, array):
        i = self.wanted.get(int(step))
        if i is not None:
            self.views[i] = array[self.fibres].copy()
            self.changed[i] = np.flatnonzero(self.since[self.fibres])
            self.since[:] = False


def parse_fibres(text: str | None, count: int) -> np.ndarray:
    """``--fibres``: ``N`` (the first N), ``A:B`` (indices A to B - 1), or None (every fibre)."""
    if text is None:
        return np.arange(count)
    try:
        if ":" in text:
            a, b = (int(v) if v else d for v, d in zip(text.split(":", 1), (0, count), strict=True))
        else:
            a, b = 0, int(text)
    except ValueError:
        raise AnimateError(f"--fibres must be N or A:B (fibre indices), got {text!r}") from None
    if not 0 <= a < b <= count:
        raise AnimateError(f"--fibres {text}: the array has fibres 0 to {count - 1}; give 0 <= A < B <= {count}")
    return np.arange(a, b)


def step_at(parts, at: str | float) -> int:
    """The step at ``at``: a fraction of the whole path (0.5), or of one phase (``drag:0.5``)."""
    positions = parts.path.positions(parts.scene.numerics.step)
    text = str(at)
    phase_name, _, fraction = text.rpartition(":")
    try:
        f = float(fraction)
    except ValueError:
        raise AnimateError(f"--at must be a fraction, or PHASE:FRACTION (load, drag, unload), got {text!r}") from None
    if not (math.isfinite(f) and 0 <= f <= 1):
        raise AnimateError(f"--at: the fraction must lie in [0, 1], got {fraction!r}")
    if phase_name:
        names = {str(p): p for p in Phase}
        if phase_name not in names:
            raise AnimateError(f"--at {text}: unknown phase {phase_name!r} (one of {', '.join(names)})")
        rows = np.flatnonzero(np.asarray(parts.path.phase(positions)) == names[phase_name])
        if len(rows) == 0:
            raise AnimateError(f"--at {text}: the path has no {phase_name} phase")
        # the phase begins at the breakpoint that ends the one before (a breakpoint belongs to the phase it ends)
        lo, hi = positions[max(rows[0] - 1, 0)], positions[rows[-1]]
    else:
        lo, hi = 0.0, positions[-1]
    return int(np.argmin(np.abs(positions - (lo + f * (hi - lo)))))


def record(scene, steps: np.ndarray | None = None, frames: int = 100, fibres: str | None = None,
           progress: Callable[[float], None] | None = None) -> Frames:  # fmt: skip
    """Run ``scene`` once, keeping the array view at ``steps`` (default ``frames`` steps evenly spread)."""
    # the run keeps no event log of its own: the recorder sees every event through the hook
    scene = scene_from_dict({**tomllib.loads(dump_scene(scene)), "output": {"events": "none"}}, source="<scene>")
    parts = assemble(scene)
    positions = parts.path.positions(scene.numerics.step)
    if steps is None:
        if frames < 1:
            raise AnimateError(f"--frames must be at least 1, got {frames}")
        steps = np.unique(np.round(np.linspace(0, len(positions) - 1, min(frames, len(positions)))).astype(int))
    drawn = parse_fibres(fibres, parts.fibres.count)
    recorder = _Recorder(np.asarray(steps), drawn, parts.fibres.count)
    result = simulate(scene, observers=[recorder], progress=progress)
    return Frames(result, parts, np.asarray(steps), positions[np.asarray(steps)], recorder.views, recorder.changed,
                  drawn)  # fmt: skip


class Drawing:
    """The figure of one frame, its artists updated in place from frame to frame."""

    def __init__(self, frames: Frames, width: float = 11.0, window: str = "since the last frame"):
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure

        self.frames = frames
        parts = frames.parts
        f = parts.fibres
        sel = frames.fibres
        self.rx, self.ry = f.root_x[sel], f.root_y[sel]
        tips = np.concatenate([np.column_stack([v["tip_x"], v["tip_y"]]) for v in frames.views])
        reach = float(np.max(f.rest_length[sel])) if hasattr(f, "rest_length") else 20e-6
        self.lo = min(float(self.rx.min()), float(tips[:, 0].min())) - 0.3 * reach
        self.hi = max(float(self.rx.max()), float(tips[:, 0].max())) + 0.3 * reach
        self.top = float(self.ry.max())
        self.bottom = min(float(tips[:, 1].min()), self.top - reach) - 0.4 * reach
        aspect = (self.top + 0.1 * reach - self.bottom) / (self.hi - self.lo)
        upper = max(1.6, min(6.0, width * aspect))
        self.fig = Figure(figsize=(width, upper + 2.6), layout="constrained")
        ax, tax = self.fig.subplots(2, 1, height_ratios=(upper, 2.3))
        self.ax, self.tax = ax, tax
        ax.set_xlim(self.lo * MICRO, self.hi * MICRO)
        ax.set_ylim(self.bottom * MICRO, (self.top + 0.1 * reach) * MICRO)
        ax.set_aspect("equal", adjustable="datalim" if upper >= 6.0 or upper <= 1.6 else "box")
        ax.axhline(self.top * MICRO, color="k", lw=2)
        ax.set_xlabel("x (um)")
        ax.set_ylabel("y (um), backing above")
        self.xs = np.linspace(self.lo, self.hi, 1500)
        (self.surface_line,) = ax.plot([], [], color="0.3", lw=1)
        from matplotlib.patches import Polygon

        self.fill = ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, color="0.85", lw=0, zorder=0))
        self.shafts = LineCollection([], lw=1.2)
        ax.add_collection(self.shafts)
        (self.marks,) = ax.plot([], [], "o", ms=7, mfc="none", mec="k", mew=1.0, label=f"changed mode {window}")
        for mode, colour in MODE_COLOURS.items():
            ax.plot([], [], color=colour, lw=2, label=MODE_LABELS[mode])
        self.fig.legend(*ax.get_legend_handles_labels(), loc="outside upper center", fontsize=8, ncols=6)
        self.title = ax.set_title("", fontsize=9)
        t = frames.result.trace
        s = t.path_position * MICRO
        tax.plot(s, t.normal_force * MICRO, color="tab:blue", lw=1, label="normal (> 0 compressive)")
        tax.plot(s, t.shear_force * MICRO, color="tab:orange", lw=1, label="shear (> 0 resists the drag)")
        for x in t.path_position[np.flatnonzero(np.diff(t.phase))] * MICRO:
            tax.axvline(x, color="0.5", ls="--", lw=0.8)
        tax.axhline(0, color="0.6", lw=0.8)
        self.cursor = tax.axvline(0, color="k", lw=1.2)
        tax.set_xlabel("path position (um): load | drag | unload")
        tax.set_ylabel(f"force on all {parts.fibres.count} fibres (uN)")
        tax.legend(fontsize=7, loc="upper right")
        tax.grid(alpha=0.3)

    def moving(self) -> list:
        """The artists a frame changes."""
        return [self.fill, self.surface_line, self.shafts, self.marks, self.title, self.cursor]

    def show(self, i: int) -> None:
        frames, parts = self.frames, self.frames.parts
        view, changed, s = frames.views[i], frames.changed[i], float(frames.positions[i])
        ox, oy = (float(v) for v in parts.path.offset(s))
        with np.errstate(invalid="ignore"):
            ys = oy + np.asarray(parts.surface.height(self.xs - ox), dtype=float)
        self.surface_line.set_data(self.xs * MICRO, ys * MICRO)
        lows = np.full(2, self.bottom)
        self.fill.set_xy(np.column_stack([np.r_[self.xs, self.xs[::-1][[0, -1]]], np.r_[ys, lows]]) * MICRO)
        segments = np.stack([np.column_stack([self.rx, self.ry]), np.column_stack([view["tip_x"], view["tip_y"]])],
                            axis=1) * MICRO  # fmt: skip
        self.shafts.set_segments(segments)
        self.shafts.set_color([MODE_COLOURS[Mode(int(m))] for m in view["mode"]])
        self.marks.set_data(view["tip_x"][changed] * MICRO, view["tip_y"][changed] * MICRO)
        self.cursor.set_xdata([s * MICRO, s * MICRO])
        counts = np.bincount(view["mode"].astype(int), minlength=5)
        phase = str(Phase(int(parts.path.phase(s))))
        where = "" if len(frames.fibres) == parts.fibres.count else (
            f" (fibres {frames.fibres[0]}-{frames.fibres[-1]} of {parts.fibres.count})")  # fmt: skip
        sc = parts.scene
        self.title.set_text(
            f"{sc.tip.law} tips, theta0 = {sc.array.angle_deg:g} deg, {sc.surface.kind} surface{where}: "
            f"s = {s * MICRO:.2f} um ({phase}); "
            + ", ".join(f"{MODE_LABELS[Mode(m)]} {counts[m]}" for m in range(5) if counts[m])
            + f"; {len(changed)} changed mode"
        )


def snapshot(scene, at: str | float = 0.5, fibres: str | None = None, progress=None):
    """The figure of ``scene`` at ``at`` (a fraction of the path, or ``"drag:0.5"``): Fig. 4 of the paper
    for any scene. Tips ringed: those that changed mode in the step that ends there."""
    parts = assemble(scene)
    k = step_at(parts, at)
    positions = parts.path.positions(scene.numerics.step)
    steps = np.array([k - 1, k]) if k > 0 else np.array([0])
    frames = record(scene, steps=steps, fibres=fibres, progress=progress)
    window = "in this step" if k == 0 else f"in this step ({(positions[k] - positions[k - 1]) * 1e9:.3g} nm of path)"
    drawing = Drawing(frames, window=window)
    drawing.show(len(steps) - 1)
    return drawing.fig


def animate(scene, output: str | Path, frames: int = 100, fibres: str | None = None, fps: int = 12,
            progress: Callable[[str, int, int], None] | None = None) -> Path:  # fmt: skip
    """Write the run of ``scene`` as an animation (``.gif``; ``.mp4`` where ffmpeg is installed), whole
    or not at all. ``progress(stage, done, total)``: stage "simulating" (done in per cent), then "frames"."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    output = Path(output)
    suffix = output.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise AnimateError(f"cannot write {str(output)!r}: the file name must end in .gif or .mp4")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise AnimateError("an .mp4 needs ffmpeg, which is not installed here; write a .gif instead")
    if not (isinstance(fps, int) and 1 <= fps <= 50):
        raise AnimateError(f"--fps must be an integer from 1 to 50, got {fps!r}")
    sim = None if progress is None else (lambda f: progress("simulating", int(round(100 * f)), 100))
    record_ = record(scene, frames=frames, fibres=fibres, progress=sim)
    drawing = Drawing(record_)
    drawing.fig.set_dpi(80)
    canvas = FigureCanvasAgg(drawing.fig)
    count = len(record_.views)
    drawing.show(count - 1)  # lay the figure out once, on the frame with the longest title, then keep it
    canvas.draw()
    drawing.fig.set_layout_engine("none")
    # blitting: what stays is drawn once, what moves is drawn over it in each frame
    moving = drawing.moving()
    for artist in moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(drawing.fig.bbox)
    output.parent.mkdir(parents=True, exist_ok=True)
    tmp = output.with_name(f".{output.name}.{os.getpid()}.tmp{suffix}")
    try:
        with _writer(suffix, tmp, canvas.get_width_height(), fps) as add:
            for i in range(count):
                drawing.show(i)
                canvas.restore_region(background)
                for artist in moving:
                    drawing.fig.draw_artist(artist)
                add(np.asarray(canvas.buffer_rgba()).copy())
                if progress is not None:
                    progress("frames", i + 1, count)
        tmp.replace(output)
    finally:
        tmp.unlink(missing_ok=True)
    return output


def _palette():
    """A GIF palette of the figure's colours: each mode's, the traces', black and the greys, each blended
    with white and with the surface's grey (the edges of antialiased lines)."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    bases = [*MODE_COLOURS.values(), "k", "0.3", "0.6"]
    colours = [np.linspace(0, 1, 40)[:, None] * np.ones(3)]  # greys
    for base in bases:
        c = np.array(to_rgb(base))
        for under in (np.ones(3), np.full(3, 0.85)):
            colours.append(c + np.linspace(0, 1, 10, endpoint=False)[:, None] * (under - c))
    rgb = (np.concatenate(colours)[:256] * 255).round().astype(np.uint8)
    image = Image.new("P", (1, 1))
    image.putpalette(rgb.ravel().tolist() + [0] * (768 - rgb.size))
    return image


@contextlib.contextmanager
def _writer(suffix: str, path: Path, size: tuple[int, int], fps: int):
    """``add(rgba)`` for each frame: a GIF by Pillow (matplotlib's own dependency), an MP4 by ffmpeg."""
    if suffix == ".gif":
        from PIL import Image

        frames = []
        palette = _palette()

        def add(rgba):
            frames.append(Image.fromarray(rgba[..., :3]).quantize(palette=palette, dither=Image.Dither.NONE))

        yield add
        frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=round(1000 / fps),
                       loop=0, optimize=True)  # fmt: skip
        return
    width, height = size
    command = [shutil.which("ffmpeg") or "ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba",
               "-s", f"{width}x{height}", "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
               "-pix_fmt", "yuv420p", "-f", "mp4", str(path)]  # fmt: skip
    proc = subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    stdin, stderr = cast("IO[bytes]", proc.stdin), cast("IO[bytes]", proc.stderr)  # both pipes
    try:
        yield lambda rgba: stdin.write(rgba.tobytes())
    finally:
        stdin.close()
        err = stderr.read().decode(errors="replace")
        stderr.close()
        if proc.wait() != 0:
            raise AnimateError(f"ffmpeg failed writing {path}: {err.strip()}")
