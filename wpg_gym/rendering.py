"""A top-down view of the safe-walk env: feet, footstep proposal/certificate, obstacles, plan, goal.

:class:`Scene` is a plain snapshot of what to draw (world frame, metres);
:class:`Renderer` turns it into an RGB array or shows it in a window.

``rgb_array`` draws with :class:`matplotlib.figure.Figure` on an Agg canvas,
without pyplot (no global figure state, no display needed). matplotlib is
imported inside :class:`Renderer`, so ``import wpg_gym`` stays light. One
figure is kept per renderer and every artist is created once; a frame only
updates their data and visibility (about 20 ms of CPU at 640×640, most of it
text), so a frame depends on its scene alone, not on earlier frames.

The view has a fixed scale: ``view`` metres from the centre to the left and
right edges (the vertical half-extent follows the pixel aspect). It follows
the CoM, and when the robot and the goal circle fit in the window together it
shifts — as little as possible — so that both are shown. Between "fits" and
"misses fitting by ``view`` metres" the centre blends linearly from
the fitted centre back to the CoM, so the camera never jumps.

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
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .geometry import foot_polygon

__all__ = ["Scene", "Renderer"]

LEFT_COLOUR = "tab:blue"
RIGHT_COLOUR = "tab:red"
OBSTACLE_FACE = "0.62"
OBSTACLE_EDGE = "0.35"
REQUIRED_COLOUR = "tab:orange"
PROPOSAL_COLOUR = "tab:green"
CERTIFIED_COLOUR = "darkgreen"
GOAL_COLOUR = "gold"
GOAL_EDGE = "darkgoldenrod"
COM_COLOUR = "black"
PLAN_COM_COLOUR = "tab:purple"
PLAN_COP_COLOUR = "tab:brown"
TRAIL_COLOUR = "0.25"
COLLIDED_FACE = "#ffe3e3"
COLLIDED_EDGE = "#d62728"

#: pixels per inch of the figure (only fixes the size of text and lines)
_DPI = 100.0
#: the axes box inside the figure, in pixels: left, right, bottom, top margins
_MARGINS = (42, 8, 28, 8)
#: the velocity arrow of a moving circle shows its displacement over this time (s)
ARROW_TIME = 1.0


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
    time: float = 0.0  # moving circles are drawn at center + velocity * time
    plan_com: np.ndarray | None = None  # (N, 2)
    plan_cop: np.ndarray | None = None  # (N, 2)
    com: np.ndarray | None = None  # (2,)
    com_trail: np.ndarray | None = None  # (k, 2)
    goal: np.ndarray | None = None  # (2,)
    goal_radius: float = 0.3
    text: Sequence[str] = ()  # lines in the top-left corner
    collided: bool = False  # red-tinted frame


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

    width, height: frame size in pixels; view: half-width (m) of the window.
    All artists are created once; a frame only updates their data, so a frame
    depends on its scene alone (not on the frames drawn before it).
    """

    def __init__(self, width: int = 640, height: int = 640, view: float = 3.0) -> None:
        width, height = int(width), int(height)
        if width < 64 or height < 64:
            raise ValueError(f"Renderer: width and height must be >= 64 pixels, got {width}x{height}")
        if not (math.isfinite(view) and view > 0):
            raise ValueError(f"Renderer.view: must be a positive half-width in metres, got {view}")
        self.width, self.height, self.view = width, height, float(view)
        self._window: Any = None  # pyplot figure of human()
        self._image: Any = None

        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection, PolyCollection
        from matplotlib.colors import to_rgba
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Polygon
        from matplotlib.ticker import MultipleLocator

        # a hair over the pixel count: Agg truncates width*dpi to an int
        self._fig = Figure(figsize=((width + 1e-3) / _DPI, (height + 1e-3) / _DPI), dpi=_DPI)
        self._canvas = FigureCanvasAgg(self._fig)
        self._fig.patch.set_facecolor("white")
        left, right, bottom, top = _MARGINS
        ax_w, ax_h = width - left - right, height - bottom - top
        ax = self._fig.add_axes([left / width, bottom / height, ax_w / width, ax_h / height])
        ax.set_autoscale_on(False)
        ax.set_axisbelow(True)
        ax.grid(True, color="0.85", linewidth=0.6)
        step = _tick_step(2.0 * self.view)
        ax.xaxis.set_major_locator(MultipleLocator(step))
        ax.yaxis.set_major_locator(MultipleLocator(step))
        ax.tick_params(labelsize=7, length=3, pad=2)
        ax.set_xlabel("x (m)", fontsize=7, labelpad=1)
        ax.set_ylabel("y (m)", fontsize=7, labelpad=1)
        self._ax = ax
        # half-extents of the window (m): equal aspect by construction (same m/pixel on both axes)
        self._half = (self.view, self.view * ax_h / ax_w)
        self.center = np.zeros(2)  # centre of the last frame's window (world, m)
        self._set_limits(self.center)

        def line(**kw: Any) -> Any:
            return ax.add_line(Line2D([], [], **kw))

        def poly(**kw: Any) -> Any:
            return ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, **kw))

        a: dict[str, Any] = {}
        a["discs"] = ax.add_collection(PolyCollection(
            [], facecolors=OBSTACLE_FACE, edgecolors=OBSTACLE_EDGE, linewidths=1.0, zorder=2))
        a["boundaries"] = ax.add_collection(LineCollection([], colors=OBSTACLE_EDGE, linewidths=2.0, zorder=2))
        a["points"] = line(marker="x", color=OBSTACLE_EDGE, markersize=6, linestyle="none", zorder=2.5)
        a["arrows"] = ax.add_collection(LineCollection([], colors=OBSTACLE_EDGE, linewidths=1.2, zorder=2.5))
        a["heads"] = ax.add_collection(PolyCollection(
            [], facecolors=OBSTACLE_EDGE, edgecolors="none", zorder=2.5))
        a["rings"] = ax.add_collection(LineCollection(
            [], colors=REQUIRED_COLOUR, linewidths=1.2, linestyles="--", zorder=3))
        a["goal_disc"] = poly(facecolor=to_rgba(GOAL_COLOUR, 0.25), edgecolor=GOAL_EDGE, linewidth=1.0, zorder=3.4)
        a["goal"] = line(marker="*", markersize=16, color=GOAL_COLOUR, markeredgecolor=GOAL_EDGE,
                         markeredgewidth=0.8, linestyle="none", zorder=3.6)
        a["trail"] = line(color=TRAIL_COLOUR, linewidth=1.0, alpha=0.8, zorder=4)
        a["plan_cop"] = line(color=PLAN_COP_COLOUR, linewidth=0.8, zorder=4.1)
        a["plan_com"] = line(color=PLAN_COM_COLOUR, linewidth=0.8, marker="o", markersize=2.0, zorder=4.2)
        for side, colour in (("left", LEFT_COLOUR), ("right", RIGHT_COLOUR)):
            a[side] = poly(edgecolor=colour, linewidth=1.6, zorder=5)
            a[side + "_toe"] = line(linewidth=1.0, zorder=5.1)
        a["proposal"] = poly(facecolor="none", edgecolor=PROPOSAL_COLOUR, linewidth=1.6, linestyle="--", zorder=6.0)
        a["certified"] = poly(facecolor="none", edgecolor=CERTIFIED_COLOUR, linewidth=1.6, zorder=6.1)
        a["com"] = line(marker="o", markersize=7, markerfacecolor="white", markeredgecolor=COM_COLOUR,
                        markeredgewidth=1.5, linestyle="none", zorder=7)
        a["com_cross"] = line(marker="+", markersize=7, color=COM_COLOUR, markeredgewidth=1.2,
                              linestyle="none", zorder=7.1)
        a["text"] = ax.text(0.012, 0.988, "", transform=ax.transAxes, ha="left", va="top", family="monospace",
                            fontsize=8, zorder=10,
                            bbox=dict(boxstyle="round,pad=0.3", facecolor="white", edgecolor="0.7", alpha=0.85))
        self._artists = a

    # ------------------------------------------------------------------ public API
    def rgb_array(self, scene: Scene) -> np.ndarray:
        """The frame as an (height, width, 3) uint8 array."""
        self._check_open()
        self._draw(scene)
        self._canvas.draw()
        buf = np.asarray(self._canvas.buffer_rgba())
        if buf.shape[:2] != (self.height, self.width):  # pragma: no cover - guarded by the figsize nudge
            raise RuntimeError(
                f"Renderer: canvas is {buf.shape[1]}x{buf.shape[0]}, expected {self.width}x{self.height}")
        return np.ascontiguousarray(buf[:, :, :3])

    def world_to_pixel(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the pixel showing world point (x, y) in the last frame (row 0 at the top).

        The result may lie outside the frame when the point is out of view.
        """
        self._check_open()
        dx, dy = self._ax.transData.transform((float(x), float(y)))
        return int(math.floor(self.height - dy)), int(math.floor(dx))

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
            self._fig = self._canvas = self._ax = None
            self._artists = {}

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
        """Centre on ``anchor`` (the CoM), shifted minimally to show robot + goal when they fit."""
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
        return (1.0 - w) * fitted + w * anchor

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
        proposal = _pose(scene.proposal, "proposal")
        certified = _pose(scene.certified, "certified")
        trail = _path(scene.com_trail, "com_trail")
        plan_cop = _path(scene.plan_cop, "plan_cop")
        plan_com = _path(scene.plan_com, "plan_com")
        t = float(scene.time)

        # ---- view: follow the CoM (or the feet), fit the goal in when possible
        foot_pts = [foot_polygon(p, length, width) for p in feet if p is not None]
        if com is not None:
            anchor = com
        elif foot_pts:
            anchor = np.mean([p[:2] for p in feet if p is not None], axis=0)
        else:
            anchor = np.zeros(2)
        self.center = self._view_center(np.vstack([*foot_pts, anchor[None, :]]), anchor, goal, scene.goal_radius)
        self._set_limits(self.center)
        hx, hy = self._half
        reach = 2.0 * math.hypot(hx, hy)  # longer than any line across the window
        head = 0.025 * self.view  # arrow head length (m)

        # ---- frame
        collided = bool(scene.collided)
        self._ax.set_facecolor(COLLIDED_FACE if collided else "white")
        for sp in self._ax.spines.values():
            sp.set_edgecolor(COLLIDED_EDGE if collided else "black")
            sp.set_linewidth(4.0 if collided else 0.8)

        # ---- obstacles: what each kind draws of itself (obstacles.Shape), at the scene's time
        bodies, lines, reqs, points, shafts, heads = [], [], [], [], [], []
        for i, ob in enumerate(obstacles):
            sh = ob.shape(t, required[i] if required else None, self.center, reach)
            bodies += sh.body
            lines += sh.lines
            reqs += sh.required
            if sh.point is not None:
                points.append(sh.point)
            if sh.moving:
                shaft, tip = _arrow(np.asarray(sh.position, dtype=float), ARROW_TIME * np.asarray(sh.velocity), head)
                shafts.append(shaft)
                heads.append(tip)
        a["discs"].set_verts(bodies)
        a["boundaries"].set_segments(lines)
        a["rings"].set_segments(reqs)
        a["arrows"].set_segments(shafts)
        a["heads"].set_verts(heads)
        _set_points(a["points"], np.array(points).reshape(-1, 2))

        # ---- goal
        if goal is not None and scene.goal_radius > 0:
            a["goal_disc"].set_xy(goal + float(scene.goal_radius) * _UNIT_CIRCLE)
            a["goal_disc"].set_visible(True)
        else:
            a["goal_disc"].set_visible(False)
        _set_points(a["goal"], goal)

        # ---- paths
        _set_points(a["trail"], trail)
        _set_points(a["plan_cop"], plan_cop)
        _set_points(a["plan_com"], plan_com)

        # ---- feet, proposal, certificate
        for side, pose, colour in (("left", feet[0], LEFT_COLOUR), ("right", feet[1], RIGHT_COLOUR)):
            support = side == scene.support
            self._set_foot(a[side], pose, length, width)
            a[side].set_facecolor(colour if support else "none")
            toe = None
            if pose is not None:
                tip = pose[:2] + 0.5 * length * np.array([math.cos(pose[2]), math.sin(pose[2])])
                toe = np.array([pose[:2], tip])
            _set_points(a[side + "_toe"], toe)
            a[side + "_toe"].set_color("white" if support else colour)
        self._set_foot(a["proposal"], proposal, length, width)
        self._set_foot(a["certified"], certified, length, width)

        # ---- CoM
        _set_points(a["com"], com)
        _set_points(a["com_cross"], com)

        # ---- text
        lines = [str(s) for s in scene.text if str(s)]
        a["text"].set_text("\n".join(lines))
        a["text"].set_visible(bool(lines))

    @staticmethod
    def _set_foot(patch: Any, pose: np.ndarray | None, length: float, width: float) -> None:
        if pose is None:
            patch.set_visible(False)
            return
        patch.set_xy(foot_polygon(pose, length, width))
        patch.set_visible(True)


#: a closed unit circle as a polygon (fine enough for radii up to the window size)
_UNIT_CIRCLE = np.column_stack([np.cos(np.linspace(0.0, 2.0 * math.pi, 97)[:-1]),
                                np.sin(np.linspace(0.0, 2.0 * math.pi, 97)[:-1])])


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
