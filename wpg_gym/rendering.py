"""A top-down view of the safe-walk env: feet, footstep proposal/certificate, obstacles, plan, goal.

:class:`Scene` is a plain snapshot of what to draw (world frame, metres);
:class:`Renderer` turns it into an RGB array or shows it in a window.

A frame has three strips: the status text on top, the view (the world,
with tick labels in metres) and the legend below. Neither text nor legend
lies over the view, so they never hide the robot. In the view: the feet
(the support foot filled; a toe line shows the heading), the proposed
footstep as a dashed outline, the certified one as a solid outline (both a
few pixels larger than a foot, so the foot that lands there keeps its own
edge; an arrow joins them when they are more than ``CORRECTION_SHOWN``
apart), static obstacles in grey, moving ones (people) hatched orange with
a velocity arrow (``ARROW_TIME``) and a dashed predicted path
(``PATH_TIME``), the required distances dashed, the planned CoM and CoP,
the CoM and its trail, and the goal. Obstacles are drawn only through
their ``shape()`` (:class:`wpg_gym.obstacles.Shape`), so a new kind needs
no change here.

``rgb_array`` draws with :class:`matplotlib.figure.Figure` on an Agg canvas,
without pyplot (no global figure state, no display needed). matplotlib is
imported inside :class:`Renderer`, so ``import wpg_gym`` stays light. One
figure is kept per renderer and every artist is created once; a frame only
updates their data and visibility, so a frame depends on its scene alone,
not on earlier frames. The legend lists what a frame can show, static
obstacles, people and required distances only when the frame has some
(:data:`LEGEND_KINDS`); each variant is drawn once and its pixels are pasted
into every frame that shows the same kinds (about 25 ms of CPU a frame at
640×640, most of it text), in a strip sized for the whole legend.
:meth:`Renderer.fix_view` pins the window (frames side by side then share
their axes); by default it follows the robot, as below.

The view has a fixed scale: ``view`` metres from the centre to the left and
right edges (the vertical half-extent follows the pixel aspect; the default
1.3 m makes a foot about 30 px long at 640 px). It follows the CoM, and
when the robot and the goal circle fit in the window together it shifts —
as little as possible, and by at most ``MAX_SHIFT`` of the half-extents, so
that the robot stays off the edges — so that both are shown. Between "fits"
and "misses fitting by ``view`` metres" the centre blends linearly from the
fitted centre back to the CoM, so the camera never jumps. A goal out of
view is shown by an arrow at the edge of the view, pointing at it, with its
distance from the CoM.

:meth:`Renderer.human` shows the ``rgb_array`` frame in one pyplot window,
updated in place. Without a display (or with a matplotlib backend that opens
no window) it still draws the frame, off-screen, and warns once per process:
a ``render_mode="human"`` env runs on a headless machine (CI, a cluster).
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .geometry import foot_polygon

__all__ = ["Scene", "Renderer"]

# colours: one per thing a frame tells apart (the legend lists them)
LEFT_COLOUR = "#1f77b4"
RIGHT_COLOUR = "#d62728"
PROPOSAL_COLOUR = "#e0218a"  # dashed outline
CERTIFIED_COLOUR = "#138a36"  # solid outline
STATIC_FACE = "0.6"
STATIC_EDGE = "0.3"
PERSON_FACE = "#f59b42"  # hatched
PERSON_EDGE = "#a3530a"  # also its velocity arrow and predicted path
REQUIRED_COLOUR = "#7b3fa0"
GOAL_COLOUR = "gold"
GOAL_EDGE = "darkgoldenrod"
COM_COLOUR = "black"
PLAN_COM_COLOUR = "#0f8b8d"
PLAN_COP_COLOUR = "#8c564b"
TRAIL_COLOUR = "0.35"
COLLIDED_FACE = "#ffe3e3"
COLLIDED_EDGE = "#d62728"

#: pixels per inch of the figure (only fixes the size of text and lines)
_DPI = 100.0
#: rows of status text in the strip above the axes; more lines are joined onto the last row
TEXT_ROWS = 2
#: pixels: per status-text row, per legend row; the narrowest legend column; padding of both strips
_TEXT_ROW_PX, _LEGEND_ROW_PX, _LEGEND_COLUMN_PX, _PAD_PX = 13, 14, 150, 4
#: pixels around the axes box: left (tick labels), right, and below it (tick labels, x label)
_LEFT_PX, _RIGHT_PX, _BELOW_PX = 40, 8, 24
#: the velocity arrow of a moving obstacle shows its displacement over this time (s)
ARROW_TIME = 1.0
#: a moving obstacle's predicted path (dashed) is drawn this far ahead (s)
PATH_TIME = 3.0
#: the camera moves off the CoM by at most this fraction of the half-extents, to show the goal
MAX_SHIFT = 0.5
#: a proposal and its certificate farther apart than this (m) are joined by an arrow
CORRECTION_SHOWN = 0.01
#: the legend entries listed only when a frame shows one: static obstacles, people, required distances
LEGEND_KINDS = frozenset({"static", "people", "required", "sensed"})
#: the sensed people (what the filter is given) and the sensor's field
SENSED_COLOUR = "#6a3d9a"
VIEW_FACE = "#1f78b4"


@dataclass
class Scene:
    """What one frame shows; poses are (x, y, yaw) in the world frame, lengths in metres."""

    feet: tuple[np.ndarray, np.ndarray]  # left, right poses
    support: str  # "left" or "right": drawn filled
    foot_size: tuple[float, float] = (0.1372, 0.058)  # length, width
    proposal: np.ndarray | None = None  # proposed landing pose: dashed outline
    certified: np.ndarray | None = None  # certified landing pose: solid outline
    obstacles: Sequence = ()  # obstacles of wpg_gym.obstacles: each drawn by its shape()
    required: Sequence[float] = ()  # required CoM distance per obstacle (parallel to obstacles)
    time: float = 0.0  # obstacles are drawn where their shape() puts them at this time
    plan_com: np.ndarray | None = None  # (N, 2)
    plan_cop: np.ndarray | None = None  # (N, 2)
    com: np.ndarray | None = None  # (2,)
    com_trail: np.ndarray | None = None  # (k, 2)
    goal: np.ndarray | None = None  # (2,)
    goal_radius: float = 0.3
    text: Sequence[str] = ()  # lines in the top-left corner
    collided: bool = False  # red-tinted frame
    #: what the robot senses (the crowd levels): the people as the filter is given them (each drawn by its
    #: shape(), its ring at the widened required distance), and the sensor's field as a polygon (k, 2)
    sensed: Sequence = ()
    sensed_required: Sequence[float] = ()
    view_field: np.ndarray | None = None


def _vector(p: Any, what: str, n: int, name: str) -> np.ndarray | None:
    """The first n entries of p as floats: None when p is absent or not finite; too few raise."""
    if p is None:
        return None
    a = np.asarray(p, dtype=float).ravel()
    if a.size < n:
        raise ValueError(f"Scene.{what}: {name} is needed, got {p!r}")
    return a[:n] if np.all(np.isfinite(a[:n])) else None


def _pose(p: Any, what: str) -> np.ndarray | None:
    """A finite (x, y, yaw) pose, or None when absent or not finite."""
    return _vector(p, what, 3, "a pose (x, y, yaw)")


def _point(p: Any, what: str) -> np.ndarray | None:
    """A finite (x, y) point, or None when absent or not finite."""
    return _vector(p, what, 2, "a point (x, y)")


def _path(p: Any, what: str) -> np.ndarray | None:
    """An (n, 2) array (NaN rows are kept: they break the line), or None if absent/empty."""
    if p is None:
        return None
    a = np.asarray(p, dtype=float)
    if a.size == 0:
        return None
    if a.ndim != 2 or a.shape[1] < 2:
        raise ValueError(f"Scene.{what}: an (n, 2) array is needed, got shape {a.shape}")
    return a[:, :2]


def _interactive_backend(name: str) -> bool:
    """Whether a matplotlib backend name opens windows (inline/notebook image backends do not)."""
    b = name.lower()
    if b.startswith("module://"):
        return "inline" not in b
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        gui = {x.lower() for x in backend_registry.list_builtin(BackendFilter.INTERACTIVE)}
    except ImportError:  # matplotlib < 3.9
        from matplotlib import rcsetup

        gui = {x.lower() for x in rcsetup.interactive_bk}
    return b in gui


#: whether the no-window warning of :meth:`Renderer.human` was given (once per process)
_warned_no_window = False


def _warn_no_window(reason: str) -> None:
    global _warned_no_window
    if _warned_no_window:
        return
    _warned_no_window = True
    warnings.warn(
        f"render_mode='human': no window can be opened ({reason}); frames are drawn off-screen only. "
        "Use render_mode='rgb_array' to get them.",
        RuntimeWarning,
        stacklevel=4,  # the caller of Renderer.human
    )


class Renderer:
    """Renders :class:`Scene` s top-down: ``rgb_array`` (Agg, headless) or ``human`` (a pyplot window, if any).

    width, height: frame size in pixels; view: half-width (m) of the window
    (at 640 px and the default 1.3 m, a 0.14 m foot is about 32 px long).
    legend: draw the legend strip below the axes. The status text goes in a
    strip above the axes and the legend in one below, so neither hides the
    episode. All artists are created once; a frame only updates their data,
    so a frame depends on its scene alone (not on the frames drawn before it).
    """

    def __init__(self, width: int = 640, height: int = 640, view: float = 1.3, legend: bool = True) -> None:
        width, height = int(width), int(height)
        if width < 64 or height < 64:
            raise ValueError(f"Renderer: width and height must be >= 64 pixels, got {width}x{height}")
        if not (math.isfinite(view) and view > 0):
            raise ValueError(f"Renderer.view: must be a positive half-width in metres, got {view}")
        self.width, self.height, self.view = width, height, float(view)
        self._window: Any = None  # pyplot figure of human()
        self._image: Any = None

        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.ticker import MultipleLocator

        # a hair over the pixel count: Agg truncates width*dpi to an int
        self._fig = Figure(figsize=((width + 1e-3) / _DPI, (height + 1e-3) / _DPI), dpi=_DPI)
        self._canvas = FigureCanvasAgg(self._fig)
        self._fig.patch.set_facecolor("white")
        entries = _legend_entries() if legend else []
        columns = max(1, min(len(entries), width // _LEGEND_COLUMN_PX)) if entries else 1
        legend_px = (-(-len(entries) // columns) * _LEGEND_ROW_PX + 2 * _PAD_PX) if entries else 0
        text_px = TEXT_ROWS * _TEXT_ROW_PX + 2 * _PAD_PX
        bottom = legend_px + _BELOW_PX
        ax_w, ax_h = width - _LEFT_PX - _RIGHT_PX, height - bottom - text_px
        if ax_h < 32:
            raise ValueError(
                f"Renderer: {width}x{height} pixels leave no room for the view; use a larger frame or legend=False"
            )
        ax = self._fig.add_axes([_LEFT_PX / width, bottom / height, ax_w / width, ax_h / height])
        ax.set_autoscale_on(False)
        ax.set_axisbelow(True)
        ax.grid(True, color="0.87", linewidth=0.6)
        step = _tick_step(2.0 * self.view)
        ax.xaxis.set_major_locator(MultipleLocator(step))
        ax.yaxis.set_major_locator(MultipleLocator(step))
        ax.tick_params(labelsize=7, length=3, pad=2)
        ax.set_xlabel("x (m)", fontsize=7, labelpad=0)
        ax.set_ylabel("y (m)", fontsize=7, labelpad=0)
        self._ax = ax
        # half-extents of the window (m): equal aspect by construction (same m/pixel on both axes)
        self._half = (self.view, self.view * ax_h / ax_w)
        self._m_per_px = 2.0 * self.view / ax_w
        self.center = np.zeros(2)  # centre of the last frame's window (world, m)
        self._fixed: np.ndarray | None = None  # a fixed centre (fix_view), else the view follows the CoM
        self._set_limits(self.center)
        self._artists = _make_artists(ax)
        self._artists["text"] = self._fig.text(
            _PAD_PX / width,
            1.0 - _PAD_PX / height,
            "",
            ha="left",
            va="top",
            family="monospace",
            fontsize=8,
            linespacing=1.15,
        )
        self._legend: Any = None  # the legend of the last frame
        self._entries = entries
        self._legends: dict[frozenset[str], tuple[Any, np.ndarray]] = {}
        self._kinds: frozenset[str] = LEGEND_KINDS  # what the last frame showed of the optional entries
        if entries:
            self._legend_rows = slice(height - legend_px, height)
            self._legend_box = (
                _PAD_PX / width,
                _PAD_PX / height,
                1.0 - 2 * _PAD_PX / width,
                (legend_px - 2 * _PAD_PX) / height,
            )
            self._legend = self._legend_for(LEGEND_KINDS)[0]

    def _legend_for(self, kinds: frozenset[str]) -> tuple[Any, np.ndarray]:
        """The legend of a frame showing ``kinds`` (of LEGEND_KINDS), and its strip's pixels.

        Each is drawn once per renderer and its pixels pasted into every frame that shows the same kinds
        (half the cost of a frame otherwise); its strip is sized for the whole legend, so the view never moves.
        """
        if kinds in self._legends:
            return self._legends[kinds]
        from matplotlib.legend_handler import HandlerTuple

        entries = [(h, label) for h, label, kind in self._entries if kind is None or kind in kinds]
        legend = self._fig.legend(
            [h for h, _ in entries],
            [label for _, label in entries],
            ncols=max(1, min(len(entries), self.width // _LEGEND_COLUMN_PX)),
            loc="center",
            bbox_to_anchor=self._legend_box,
            fontsize=7,
            frameon=False,
            borderpad=0.0,
            borderaxespad=0.0,
            labelspacing=0.3,
            handlelength=2.2,
            handleheight=0.9,
            handletextpad=0.5,
            columnspacing=1.6,
            handler_map={tuple: HandlerTuple(ndivide=None, pad=0.3)},
        )
        self._canvas.draw()
        pixels = np.asarray(self._canvas.buffer_rgba())[self._legend_rows].copy()
        legend.set_visible(False)
        self._legends[kinds] = (legend, pixels)
        return legend, pixels

    @property
    def shown(self) -> frozenset[str]:
        """Which of :data:`LEGEND_KINDS` the last frame showed (all of them before the first frame)."""
        return self._kinds

    def legend_strip(self, kinds: frozenset[str] | None = None) -> np.ndarray:
        """The legend strip alone, (rows, width, 3) uint8, listing ``kinds`` (default: the last frame's)."""
        self._check_open()
        if not self._entries:
            raise ValueError("Renderer.legend_strip: this renderer has no legend (legend=False)")
        pixels = self._legend_for(self._kinds if kinds is None else frozenset(kinds))[1]
        return np.ascontiguousarray(pixels[:, :, :3])

    @property
    def legend_labels(self) -> list[str]:
        """The entries of the last frame's legend (none with ``legend=False``)."""
        if self._legend is None:
            return []
        return [t.get_text() for t in self._legend.get_texts()]

    def fix_view(self, lo: Sequence[float], hi: Sequence[float], margin: float = 0.3) -> None:
        """Show the box ``lo``..``hi`` (world, m; plus ``margin``) in every frame from now on, instead of following
        the CoM: frames of one episode side by side then share their axes. :meth:`follow` undoes it."""
        lo, hi = np.asarray(lo, dtype=float) - margin, np.asarray(hi, dtype=float) + margin
        ax_box = self._ax.get_position()
        aspect = (ax_box.height * self.height) / (ax_box.width * self.width)  # half_y / half_x
        view = float(max((hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0 / aspect))
        self._set_view(view)
        self._fixed = 0.5 * (lo + hi)

    def follow(self) -> None:
        """Follow the CoM again (the default; see :meth:`fix_view`)."""
        self._fixed = None

    def limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The last frame's axis limits: (xmin, xmax), (ymin, ymax) in metres."""
        self._check_open()
        return tuple(self._ax.get_xlim()), tuple(self._ax.get_ylim())

    def _set_view(self, view: float) -> None:
        from matplotlib.ticker import MultipleLocator

        ax_box = self._ax.get_position()
        ax_w, ax_h = ax_box.width * self.width, ax_box.height * self.height
        self.view = view
        self._half = (view, view * ax_h / ax_w)
        self._m_per_px = 2.0 * view / ax_w
        step = _tick_step(2.0 * view)
        self._ax.xaxis.set_major_locator(MultipleLocator(step))
        self._ax.yaxis.set_major_locator(MultipleLocator(step))

    # ------------------------------------------------------------------ public API
    def rgb_array(self, scene: Scene) -> np.ndarray:
        """The frame as an (height, width, 3) uint8 array."""
        self._check_open()
        self._draw(scene)
        pixels = None
        if self._entries:
            self._legend, pixels = self._legend_for(self._kinds)
        self._canvas.draw()
        buf = np.asarray(self._canvas.buffer_rgba())
        if pixels is not None:
            buf[self._legend_rows] = pixels
        if buf.shape[:2] != (self.height, self.width):  # pragma: no cover - guarded by the figsize nudge
            raise RuntimeError(
                f"Renderer: canvas is {buf.shape[1]}x{buf.shape[0]}, expected {self.width}x{self.height}"
            )
        return np.ascontiguousarray(buf[:, :, :3])

    def world_to_pixel(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the pixel showing world point (x, y) in the last frame (row 0 at the top).

        The result may lie outside the frame when the point is out of view.
        """
        self._check_open()
        dx, dy = self._ax.transData.transform((float(x), float(y)))
        return int(math.floor(self.height - dy)), int(math.floor(dx))

    def layout(self) -> dict[str, tuple[int, int, int, int]]:
        """Where the parts of the last frame lie: pixel boxes (top, left, bottom, right), bottom and right exclusive.

        "view": the axes, which show the world; "legend": the legend strip's
        legend (absent with ``legend=False``); "text": the status text
        (absent when the scene had none).
        """
        self._check_open()
        r = self._canvas.get_renderer()
        boxes = {"view": self._ax.get_window_extent(r)}
        if self._legend is not None:
            boxes["legend"] = self._legend.get_window_extent(r)
        if self._artists["text"].get_visible():
            boxes["text"] = self._artists["text"].get_window_extent(r)
        h = self.height
        return {
            k: (int(math.floor(h - b.y1)), int(math.floor(b.x0)), int(math.ceil(h - b.y0)), int(math.ceil(b.x1)))
            for k, b in boxes.items()
        }

    def human(self, scene: Scene) -> None:
        """Show the frame in one interactive pyplot window (created on first use, reused after).

        Without a display or a GUI backend of matplotlib the frame is drawn off-screen only, and a
        :class:`RuntimeWarning` says so (once per process).
        """
        plt = self._pyplot()
        frame = self.rgb_array(scene)
        if plt is None:
            return
        if self._window is None or not plt.fignum_exists(self._window.number):
            plt.ion()
            fig = plt.figure(figsize=(self.width / _DPI, self.height / _DPI), dpi=_DPI)
            ax = fig.add_axes([0.0, 0.0, 1.0, 1.0])
            ax.set_axis_off()
            self._image = ax.imshow(frame, interpolation="nearest")
            self._window = fig
            plt.show(block=False)
        else:
            self._image.set_data(frame)
        self._window.canvas.draw_idle()
        plt.pause(0.001)

    def close(self) -> None:
        """Close the window (if any) and release the figure. Safe to call twice."""
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window)
            self._window = self._image = None
        if self._fig is not None:
            self._fig.clear()
            self._fig = self._canvas = self._ax = self._legend = None
            self._artists, self._legends = {}, {}

    # ------------------------------------------------------------------ internals
    def _check_open(self) -> None:
        if self._fig is None:
            raise RuntimeError("Renderer: used after close()")

    @staticmethod
    def _pyplot() -> Any:
        """pyplot, when it can open a window; else None, after the once-per-process warning."""
        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            _warn_no_window("neither DISPLAY nor WAYLAND_DISPLAY is set")
            return None
        import matplotlib

        backend = matplotlib.get_backend()
        if not _interactive_backend(backend):
            _warn_no_window(f"matplotlib backend {backend!r} opens no window")
            return None
        import matplotlib.pyplot as plt

        return plt

    def _set_limits(self, center: np.ndarray) -> None:
        hx, hy = self._half
        self._ax.set_xlim(center[0] - hx, center[0] + hx)
        self._ax.set_ylim(center[1] - hy, center[1] + hy)

    def _view_center(self, robot: np.ndarray, anchor: np.ndarray, goal: np.ndarray | None, goal_r: float) -> np.ndarray:
        """Centre on ``anchor`` (the CoM), shifted minimally to show robot + goal when they fit.

        The shift is at most ``MAX_SHIFT`` of the half-extents per axis, so the robot stays off the edges.
        """
        if goal is None:
            return anchor.copy()
        half = np.array(self._half)
        margin = 0.05 * half + 0.05
        r = max(float(goal_r), 0.0)
        pts = np.vstack([robot, goal - r, goal + r])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        a, b = hi - half + margin, lo + half - margin  # window centres that show [lo, hi], per axis
        fitted = np.where(a <= b, np.clip(anchor, a, b), 0.5 * (a + b))
        excess = float(np.max((hi - lo) - 2.0 * (half - margin)))  # > 0: they do not fit
        w = min(max(excess / half.min(), 0.0), 1.0)  # 0: fitted ... 1: follow the CoM
        shift = np.clip((1.0 - w) * (fitted - anchor), -MAX_SHIFT * half, MAX_SHIFT * half)
        return anchor + shift

    def _draw(self, scene: Scene) -> None:
        a = self._artists
        length, width = (float(v) for v in scene.foot_size)
        if scene.support not in ("left", "right"):
            raise ValueError(f"Scene.support: must be 'left' or 'right', got {scene.support!r}")
        if len(scene.feet) != 2:
            raise ValueError(f"Scene.feet: (left, right) poses are needed, got {len(scene.feet)}")
        feet = [_pose(scene.feet[0], "feet[0]"), _pose(scene.feet[1], "feet[1]")]
        obstacles = list(scene.obstacles)
        required = [float(d) for d in scene.required]
        if required and len(required) != len(obstacles):
            raise ValueError(
                f"Scene.required: one distance per obstacle is needed, got {len(required)} "
                f"for {len(obstacles)} obstacles"
            )
        com = _point(scene.com, "com")
        goal = _point(scene.goal, "goal")

        # ---- view: follow the CoM (or the feet), fit the goal in when possible
        foot_pts = [foot_polygon(p, length, width) for p in feet if p is not None]
        if com is not None:
            anchor = com
        elif foot_pts:
            anchor = np.mean([p[:2] for p in feet if p is not None], axis=0)
        else:
            anchor = np.zeros(2)
        if self._fixed is not None:
            self.center = self._fixed.copy()
        else:
            self.center = self._view_center(np.vstack([*foot_pts, anchor[None, :]]), anchor, goal, scene.goal_radius)
        self._set_limits(self.center)

        # ---- frame
        collided = bool(scene.collided)
        self._ax.set_facecolor(COLLIDED_FACE if collided else "white")
        for sp in self._ax.spines.values():
            sp.set_edgecolor(COLLIDED_EDGE if collided else "black")
            sp.set_linewidth(4.0 if collided else 0.8)

        self._draw_obstacles(obstacles, required, float(scene.time))
        self._draw_sensed(scene)
        self._draw_goal(goal, float(scene.goal_radius), anchor)

        # ---- paths
        _set_points(a["trail"], _path(scene.com_trail, "com_trail"))
        _set_points(a["plan_cop"], _path(scene.plan_cop, "plan_cop"))
        _set_points(a["plan_com"], _path(scene.plan_com, "plan_com"))

        self._draw_feet(
            scene.support, feet, _pose(scene.proposal, "proposal"), _pose(scene.certified, "certified"), length, width
        )

        # ---- CoM
        _set_points(a["com"], com)
        _set_points(a["com_cross"], com)

        # ---- status text, in the strip above the axes
        lines = [str(s) for s in scene.text if str(s)]
        if len(lines) > TEXT_ROWS:
            lines = lines[: TEXT_ROWS - 1] + ["   ".join(lines[TEXT_ROWS - 1 :])]
        a["text"].set_text("\n".join(lines))
        a["text"].set_visible(bool(lines))

    def _draw_obstacles(self, obstacles: list, required: list[float], t: float) -> None:
        """Each obstacle as its kind draws itself (obstacles.Shape); moving ones also show where they go."""
        a = self._artists
        hx, hy = self._half
        reach = 2.0 * math.hypot(hx, hy)  # longer than any line across the window
        head = 0.04 * self.view  # arrow head length (m)
        parts: dict[str, list] = {
            k: []
            for k in ("static", "people", "boundaries", "rings", "points", "people_points", "paths", "arrows", "heads")
        }
        for i, ob in enumerate(obstacles):
            sh = ob.shape(t, required[i] if required else None, self.center, reach)
            moving = sh.moving
            parts["people" if moving else "static"] += sh.body
            parts["boundaries"] += sh.lines
            parts["rings"] += sh.required
            if sh.point is not None:
                parts["people_points" if moving else "points"].append(sh.point)
            if moving and np.any(np.asarray(sh.velocity) != 0.0):  # a person standing still has no arrow
                m, v = np.asarray(sh.position, dtype=float), np.asarray(sh.velocity, dtype=float)
                parts["paths"].append(np.array([m, m + PATH_TIME * v]))
                shaft, tip = _arrow(m, ARROW_TIME * v, head)
                parts["arrows"].append(shaft)
                parts["heads"].append(tip)
        for k in ("static", "people", "heads"):
            a[k].set_verts(parts[k])
        for k in ("boundaries", "rings", "paths", "arrows"):
            a[k].set_segments(parts[k])
        for k in ("points", "people_points"):
            _set_points(a[k], np.array(parts[k]).reshape(-1, 2))
        shown = {"static": bool(parts["static"] or parts["boundaries"] or parts["points"])}
        shown["people"] = bool(parts["people"] or parts["people_points"])
        shown["required"] = bool(parts["rings"])
        self._kinds = frozenset(k for k, on in shown.items() if on)

    def _draw_sensed(self, scene: Scene) -> None:
        """The sensor's field (light) and the sensed people: a cross where each is believed, a ring at its widened
        required distance (what the filter keeps the CoM out of)."""
        a = self._artists
        field = _path(scene.view_field, "view_field")
        if field is not None and len(field) >= 3:
            a["view"].set_xy(field)
            a["view"].set_visible(True)
        else:
            a["view"].set_visible(False)
        sensed = list(scene.sensed)
        req = [float(d) for d in scene.sensed_required]
        if req and len(req) != len(sensed):
            raise ValueError(f"Scene.sensed_required: one per sensed person, got {len(req)} for {len(sensed)}")
        rings, points = [], []
        for i, ob in enumerate(sensed):
            sh = ob.shape(float(scene.time), req[i] if req else None, self.center, 1.0)
            rings += sh.required
            points.append(np.asarray(sh.position, dtype=float))
        a["sensed_rings"].set_segments(rings)
        _set_points(a["sensed_points"], np.array(points).reshape(-1, 2))
        if sensed or field is not None:
            self._kinds = self._kinds | {"sensed"}

    def _draw_goal(self, goal: np.ndarray | None, radius: float, robot: np.ndarray) -> None:
        """The goal disc and star; out of view, an arrow at the edge of the window pointing to it."""
        a = self._artists
        if goal is not None and radius > 0:
            a["goal_disc"].set_xy(goal + radius * _UNIT_CIRCLE)
            a["goal_disc"].set_visible(True)
        else:
            a["goal_disc"].set_visible(False)
        _set_points(a["goal"], goal)
        half = np.array(self._half)
        inset = 0.04 * self.view
        off = None if goal is None else goal - self.center
        if off is None or np.all(np.abs(off) <= half - inset):
            a["goal_arrow"].set_visible(False)
            a["goal_label"].set_visible(False)
            return
        u = off / float(np.hypot(*off))
        with np.errstate(divide="ignore"):
            tip = self.center + float(np.min((half - inset) / np.abs(u))) * u
        size = 0.22 * self.view
        nrm = np.array([-u[1], u[0]])
        back, neck = tip - size * u, tip - 0.45 * size * u
        a["goal_arrow"].set_xy(
            np.array(
                [
                    tip,
                    neck + 0.3 * size * nrm,
                    neck + 0.12 * size * nrm,
                    back + 0.12 * size * nrm,
                    back - 0.12 * size * nrm,
                    neck - 0.12 * size * nrm,
                    neck - 0.3 * size * nrm,
                ]
            )
        )
        a["goal_arrow"].set_visible(True)
        label = a["goal_label"]
        label.set_position(back - 0.05 * self.view * u)
        label.set_horizontalalignment("right" if u[0] > 0.4 else "left" if u[0] < -0.4 else "center")
        label.set_verticalalignment("top" if u[1] > 0.4 else "bottom" if u[1] < -0.4 else "center")
        label.set_text(f"goal {float(np.hypot(*(goal - robot))):.1f} m")
        label.set_visible(True)

    def _draw_feet(
        self,
        support: str,
        feet: list,
        proposal: np.ndarray | None,
        certified: np.ndarray | None,
        length: float,
        width: float,
    ) -> None:
        """Both feet (the support one filled, a toe line for the heading), the proposal and its certificate."""
        a = self._artists
        for side, pose, colour in (("left", feet[0], LEFT_COLOUR), ("right", feet[1], RIGHT_COLOUR)):
            on = side == support
            _set_foot(a[side], pose, length, width)
            a[side].set_facecolor(colour if on else "none")
            toe = None
            if pose is not None:
                tip = pose[:2] + 0.5 * length * np.array([math.cos(pose[2]), math.sin(pose[2])])
                toe = np.array([pose[:2], tip])
            _set_points(a[side + "_toe"], toe)
            a[side + "_toe"].set_color("white" if on else colour)
        # both a few pixels larger than a foot, so that the foot that landed there still shows its own edge
        grow = 5.0 * self._m_per_px
        _set_foot(a["certified"], certified, length + grow, width + grow)
        _set_foot(a["proposal"], proposal, length + grow, width + grow)
        shown = proposal is not None and certified is not None
        if shown and float(np.hypot(*(certified[:2] - proposal[:2]))) > CORRECTION_SHOWN:
            shaft, tip = _arrow(proposal[:2], certified[:2] - proposal[:2], 0.035 * self.view)
            _set_points(a["correction"], shaft)
            a["correction_head"].set_xy(tip)
            a["correction_head"].set_visible(True)
        else:
            _set_points(a["correction"], None)
            a["correction_head"].set_visible(False)


def _make_artists(ax: Any) -> dict[str, Any]:
    """Every artist of the view, empty; a frame fills in their data (zorder: back to front)."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import to_rgba
    from matplotlib.lines import Line2D
    from matplotlib.patches import Polygon

    def line(**kw: Any) -> Any:
        return ax.add_line(Line2D([], [], **kw))

    def poly(**kw: Any) -> Any:
        return ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, **kw))

    def lines(**kw: Any) -> Any:
        return ax.add_collection(LineCollection([], **kw))

    def polys(**kw: Any) -> Any:
        return ax.add_collection(PolyCollection([], **kw))

    a: dict[str, Any] = {}
    a["view"] = poly(facecolor=to_rgba(VIEW_FACE, 0.07), edgecolor=to_rgba(VIEW_FACE, 0.35), linewidth=0.8, zorder=1)
    a["sensed_rings"] = lines(colors=SENSED_COLOUR, linewidths=1.1, linestyles=(0, (1, 2)), zorder=3.1)
    a["sensed_points"] = line(marker="+", color=SENSED_COLOUR, markersize=8, linestyle="none", zorder=3.2)
    a["static"] = polys(facecolors=to_rgba(STATIC_FACE, 0.8), edgecolors=STATIC_EDGE, linewidths=1.0, zorder=2)
    a["people"] = polys(
        facecolors=to_rgba(PERSON_FACE, 0.55), edgecolors=PERSON_EDGE, linewidths=1.2, hatch="///", zorder=2.1
    )
    a["boundaries"] = lines(colors=STATIC_EDGE, linewidths=2.0, zorder=2.2)
    a["points"] = line(marker="x", color=STATIC_EDGE, markersize=6, linestyle="none", zorder=2.5)
    a["people_points"] = line(marker="x", color=PERSON_EDGE, markersize=6, linestyle="none", zorder=2.5)
    a["paths"] = lines(colors=PERSON_EDGE, linewidths=1.2, linestyles=(0, (4, 3)), zorder=2.4)
    a["arrows"] = lines(colors=PERSON_EDGE, linewidths=2.0, zorder=2.6)
    a["heads"] = polys(facecolors=PERSON_EDGE, edgecolors="none", zorder=2.6)
    a["rings"] = lines(colors=REQUIRED_COLOUR, linewidths=1.1, linestyles=(0, (5, 3)), zorder=3)
    a["goal_disc"] = poly(facecolor=to_rgba(GOAL_COLOUR, 0.25), edgecolor=GOAL_EDGE, linewidth=1.0, zorder=3.4)
    a["goal"] = line(
        marker="*",
        markersize=16,
        color=GOAL_COLOUR,
        markeredgecolor=GOAL_EDGE,
        markeredgewidth=0.8,
        linestyle="none",
        zorder=3.6,
    )
    a["trail"] = line(color=TRAIL_COLOUR, linewidth=1.0, alpha=0.8, zorder=4)
    a["plan_cop"] = line(color=PLAN_COP_COLOUR, linewidth=1.0, zorder=4.1)
    a["plan_com"] = line(color=PLAN_COM_COLOUR, linewidth=1.0, marker="o", markersize=2.2, zorder=4.2)
    for side, colour in (("left", LEFT_COLOUR), ("right", RIGHT_COLOUR)):
        a[side] = poly(edgecolor=colour, linewidth=1.6, zorder=5)
        a[side + "_toe"] = line(linewidth=1.2, zorder=5.1)
    a["certified"] = poly(facecolor="none", edgecolor=CERTIFIED_COLOUR, linewidth=2.2, zorder=6.0)
    a["proposal"] = poly(facecolor="none", edgecolor=PROPOSAL_COLOUR, linewidth=1.8, linestyle=(0, (3, 2)), zorder=6.1)
    a["correction"] = line(color=PROPOSAL_COLOUR, linewidth=1.2, zorder=6.2)
    a["correction_head"] = poly(facecolor=PROPOSAL_COLOUR, edgecolor="none", zorder=6.2)
    a["com"] = line(
        marker="o",
        markersize=7,
        markerfacecolor="white",
        markeredgecolor=COM_COLOUR,
        markeredgewidth=1.5,
        linestyle="none",
        zorder=7,
    )
    a["com_cross"] = line(marker="+", markersize=7, color=COM_COLOUR, markeredgewidth=1.2, linestyle="none", zorder=7.1)
    a["goal_arrow"] = poly(facecolor=GOAL_COLOUR, edgecolor=GOAL_EDGE, linewidth=1.0, zorder=8)
    a["goal_label"] = ax.text(
        0.0,
        0.0,
        "",
        fontsize=8,
        color="black",
        zorder=8,
        clip_on=True,
        bbox=dict(boxstyle="round,pad=0.2", facecolor="white", edgecolor=GOAL_EDGE, alpha=0.85),
    )
    return a


def _legend_entries() -> list[tuple[Any, str, str | None]]:
    """(handle, label, kind) of everything a frame can show, in the legend's order.

    kind: None (always listed) or one of :data:`LEGEND_KINDS` (listed when the frame shows one).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def foot(**kw: Any) -> Any:
        return Patch(**{"facecolor": "none", "linewidth": 1.6, **kw})

    return [
        (foot(edgecolor=LEFT_COLOUR), "left foot", None),
        (foot(edgecolor=RIGHT_COLOUR), "right foot", None),
        (
            (foot(facecolor=LEFT_COLOUR, edgecolor=LEFT_COLOUR), foot(facecolor=RIGHT_COLOUR, edgecolor=RIGHT_COLOUR)),
            "support (filled)",
            None,
        ),
        (foot(edgecolor=PROPOSAL_COLOUR, linestyle=(0, (3, 2)), linewidth=1.8), "proposed footstep", None),
        (foot(edgecolor=CERTIFIED_COLOUR, linewidth=2.2), "certified footstep", None),
        (Patch(facecolor=STATIC_FACE, edgecolor=STATIC_EDGE, alpha=0.8), "static obstacle", "static"),
        (
            (
                Patch(facecolor=PERSON_FACE, edgecolor=PERSON_EDGE, hatch="///", alpha=0.7),
                Line2D([], [], color=PERSON_EDGE, linewidth=1.2, linestyle=(0, (4, 3))),
            ),
            f"person, path {PATH_TIME:g} s",
            "people",
        ),
        (Line2D([], [], color=REQUIRED_COLOUR, linewidth=1.1, linestyle=(0, (5, 3))), "required distance", "required"),
        (
            (
                Patch(facecolor=VIEW_FACE, edgecolor=VIEW_FACE, alpha=0.2),
                Line2D([], [], color=SENSED_COLOUR, linewidth=1.1, linestyle=(0, (1, 2)), marker="+"),
            ),
            "sensed: field, person as believed (widened)",
            "sensed",
        ),
        (
            (
                Line2D([], [], color=PLAN_COM_COLOUR, linewidth=1.0, marker="o", markersize=2.2),
                Line2D([], [], color=PLAN_COP_COLOUR, linewidth=1.0),
            ),
            "planned CoM / CoP",
            None,
        ),
        (
            Line2D(
                [],
                [],
                color=TRAIL_COLOUR,
                marker="o",
                markersize=5,
                markerfacecolor="white",
                markeredgecolor=COM_COLOUR,
            ),
            "CoM and its trail",
            None,
        ),
        (
            Line2D([], [], marker="*", markersize=10, color=GOAL_COLOUR, markeredgecolor=GOAL_EDGE, linestyle="none"),
            "goal",
            None,
        ),
    ]


def _set_foot(patch: Any, pose: np.ndarray | None, length: float, width: float) -> None:
    if pose is None:
        patch.set_visible(False)
        return
    patch.set_xy(foot_polygon(pose, length, width))
    patch.set_visible(True)


#: a closed unit circle as a polygon (fine enough for radii up to the window size)
_UNIT_CIRCLE = np.column_stack(
    [np.cos(np.linspace(0.0, 2.0 * math.pi, 97)[:-1]), np.sin(np.linspace(0.0, 2.0 * math.pi, 97)[:-1])]
)


def _arrow(base: np.ndarray, d: np.ndarray, head: float) -> tuple[np.ndarray, np.ndarray]:
    """The shaft (2, 2) and head (3, 2) of an arrow from base along d (head length at most ``head``, m)."""
    length = float(np.hypot(*d))
    u = d / length
    nrm = np.array([-u[1], u[0]])
    tip = base + d
    h = min(head, 0.6 * length)
    back = tip - h * u
    return np.array([base, tip - 0.5 * h * u]), np.array([tip, back + 0.4 * h * nrm, back - 0.4 * h * nrm])


def _set_points(artist: Any, pts: np.ndarray | None) -> None:
    """Give a Line2D its points ((2,) or (n, 2)); hide it when there are none."""
    if pts is None or np.size(pts) == 0:
        artist.set_data([], [])
        artist.set_visible(False)
        return
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    artist.set_data(pts[:, 0], pts[:, 1])
    artist.set_visible(True)


def _tick_step(span: float) -> float:
    """The smallest 1-2-5 grid step giving at most 8 grid intervals across ``span`` metres."""
    raw = span / 8.0
    mag = 10.0 ** math.floor(math.log10(raw))
    for f in (1.0, 2.0, 5.0):
        if f * mag >= raw * (1.0 - 1e-9):
            return f * mag
    return 10.0 * mag
