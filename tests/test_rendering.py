"""The top-down renderer: frames are drawn, deterministic, and put things where they belong."""

from __future__ import annotations

import dataclasses
import sys
import time
import types
import warnings
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pytest
from matplotlib.colors import to_rgb

from wpg_gym import rendering
from wpg_gym.geometry import foot_polygon
from wpg_gym.obstacles import Circle, Shape, Wall
from wpg_gym.rendering import Renderer, Scene

W, H = 480, 400


def _scene(**kw) -> Scene:
    base = dict(
        feet=(np.array([0.0, 0.1, 0.0]), np.array([0.0, -0.1, 0.0])),
        support="left",
        proposal=np.array([0.25, -0.1, 0.1]),
        certified=np.array([0.2, -0.1, 0.0]),
        plan_com=np.column_stack([np.linspace(0.0, 0.8, 16), np.zeros(16)]),
        plan_cop=np.column_stack([np.repeat([0.0, 0.2, 0.4, 0.6], 4), np.tile([0.1, 0.1, -0.1, -0.1], 4)]),
        com=np.array([0.0, 0.0]),
        com_trail=np.column_stack([np.linspace(-0.5, 0.0, 10), np.zeros(10)]),
        text=("step 3  reward 1.0", "filter: intervened"),
    )
    base.update(kw)
    return Scene(**base)


def _grey(px: np.ndarray) -> bool:
    r, g, b = (int(v) for v in px)
    return max(r, g, b) - min(r, g, b) <= 12 and 100 <= r <= 210  # obstacle grey; not the grid (222) or white


def _rgb(colour: str) -> np.ndarray:
    return 255.0 * np.array(to_rgb(colour))


def _near(frame: np.ndarray, rc: tuple[int, int], colour: str, radius: int = 2, tol: float = 60.0) -> bool:
    """Whether a pixel within ``radius`` of (row, col) has about the given colour (an outline of a few px)."""
    r, c = rc
    patch = frame[max(r - radius, 0) : r + radius + 1, max(c - radius, 0) : c + radius + 1].astype(float)
    return bool((np.linalg.norm(patch - _rgb(colour), axis=-1) < tol).any())


def _mean_colour(frame: np.ndarray, rc: tuple[int, int], radius: int = 4) -> np.ndarray:
    r, c = rc
    return frame[r - radius : r + radius + 1, c - radius : c + radius + 1].reshape(-1, 3).astype(float).mean(axis=0)


@pytest.fixture
def renderer():
    r = Renderer(W, H, view=2.0)
    yield r
    r.close()


def test_frame_shape_dtype_and_content(renderer):
    frame = renderer.rgb_array(_scene(goal=np.array([1.0, 0.5]), obstacles=[Circle((1.0, -0.8), 0.3)], required=[0.7]))
    assert frame.shape == (H, W, 3)
    assert frame.dtype == np.uint8
    assert frame.flags.c_contiguous
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10  # not uniform: something was drawn


def test_default_size():
    r = Renderer()
    try:
        assert r.rgb_array(_scene()).shape == (640, 640, 3)
    finally:
        r.close()


def test_obstacle_centre_is_grey_and_absent_without_it(renderer):
    big = Circle((1.0, -0.6), 0.4)
    with_ob = renderer.rgb_array(_scene(obstacles=[big], required=[0.8]))
    row, col = renderer.world_to_pixel(1.0, -0.6)
    assert 0 <= row < H and 0 <= col < W
    assert _grey(with_ob[row, col]), with_ob[row, col]
    without = renderer.rgb_array(_scene())
    assert renderer.world_to_pixel(1.0, -0.6) == (row, col)  # same view: it follows the CoM
    assert not np.array_equal(with_ob[row, col], without[row, col])


def test_moving_circle_drawn_where_it_is_at_scene_time(renderer):
    ob = Circle((1.0, -1.5), 0.25, velocity=(0.0, 0.5))
    frame = renderer.rgb_array(_scene(obstacles=[ob], time=2.0))  # centre now at (1.0, -0.5)
    inside = _mean_colour(frame, renderer.world_to_pixel(1.1, -0.5 - 0.1))  # clear of the velocity arrow
    assert inside[0] > inside[2] + 50  # the person's orange, hatched
    assert tuple(_mean_colour(frame, renderer.world_to_pixel(1.1, -1.4), 1)) == (255, 255, 255)  # not at t = 0


def test_wall_shades_the_blocked_side(renderer):
    wall = Wall((0.0, 0.8), (0.0, -1.0))  # free side below y = 0.8
    frame = renderer.rgb_array(_scene(obstacles=[wall], required=[0.3]))
    assert _grey(frame[renderer.world_to_pixel(0.9, 1.1)])  # blocked side (away from the text box)
    assert tuple(frame[renderer.world_to_pixel(-0.9, 0.2)]) == (255, 255, 255)  # free side, off the grid


def test_feet_colours_and_support_filled():
    r = Renderer(W, H, view=0.4)  # close up: a foot is ~50 px long
    try:
        frame = r.rgb_array(
            _scene(proposal=None, certified=None, plan_com=None, plan_cop=None, com=None, com_trail=None, text=())
        )
        # the support (left) foot is filled blue (between its centre and its heel: clear of the toe line)
        red, green, blue = (int(v) for v in frame[r.world_to_pixel(-0.03, 0.1)])
        assert blue > red + 60 and blue > green + 30
        # the swing (right) foot is an outline: inside is background, its heel edge is red
        assert tuple(frame[r.world_to_pixel(-0.03, -0.1)]) == (255, 255, 255)
        corners = foot_polygon((0.0, -0.1, 0.0), 0.1372, 0.058)
        heel_mid = 0.5 * (corners[1] + corners[2])
        red, green, blue = (int(v) for v in frame[r.world_to_pixel(*heel_mid)])
        assert red > green + 60 and red > blue + 60
    finally:
        r.close()


def test_equal_aspect_and_follow_cam(renderer):
    renderer.rgb_array(_scene(com=np.array([5.0, -3.0]), feet=(np.array([5.0, -2.9, 0.0]), np.array([5.0, -3.1, 0.0]))))
    top, left, bottom, right = renderer.layout()["view"]
    r0, c0 = renderer.world_to_pixel(5.0, -3.0)
    assert abs(c0 - (left + right) / 2) <= 2 and abs(r0 - (top + bottom) / 2) <= 2  # CoM in the middle of the view
    r1, c1 = renderer.world_to_pixel(6.0, -3.0)
    r2, c2 = renderer.world_to_pixel(5.0, -2.0)
    assert r1 == r0 and c2 == c0
    assert abs((c1 - c0) - (r0 - r2)) <= 1  # the same pixels per metre on both axes


def test_view_fits_goal_when_it_can(renderer):
    # 2.5 m ahead does not fit a 2 m half-width window around the CoM, but robot + goal fit together
    renderer.rgb_array(_scene(goal=np.array([2.5, 0.0]), goal_radius=0.2))
    row, col = renderer.world_to_pixel(2.5 + 0.2, 0.0)
    assert col < W
    row, col = renderer.world_to_pixel(-0.1, 0.0)  # the robot too
    assert col >= 0
    # far away: the camera stays on the CoM
    renderer.rgb_array(_scene(goal=np.array([40.0, 0.0])))
    assert np.allclose(renderer.center, [0.0, 0.0])


def test_view_moves_continuously_as_goal_comes_into_reach(renderer):
    centres = []
    for gx in np.linspace(8.0, 1.0, 71):
        renderer.rgb_array(_scene(goal=np.array([gx, 0.0])))
        centres.append(renderer.center.copy())
    jumps = np.abs(np.diff(np.array(centres), axis=0)).max()
    assert jumps < 0.2  # goal steps of 0.1 m: the camera never moves more than twice as far


def test_deterministic_and_independent_of_history(renderer):
    a = _scene(
        obstacles=[Circle((1.0, 0.5), 0.3, (0.1, 0.0)), Wall((0.0, -1.2), (0.0, 1.0))],
        required=[0.6, 0.35],
        time=1.5,
        goal=np.array([1.5, 0.0]),
        collided=True,
    )
    first = renderer.rgb_array(a)
    renderer.rgb_array(_scene(support="right", text=("something else",), goal=np.array([9.0, 9.0])))
    again = renderer.rgb_array(dataclasses.replace(a))
    assert np.array_equal(first, again)
    other = Renderer(W, H, view=2.0)
    try:
        assert np.array_equal(first, other.rgb_array(a))
    finally:
        other.close()


def test_frames_are_copies(renderer):
    f1 = renderer.rgb_array(_scene())
    keep = f1.copy()
    renderer.rgb_array(_scene(collided=True))
    assert np.array_equal(f1, keep)


def test_empty_and_missing_parts(renderer):
    minimal = Scene(feet=(np.array([0.0, 0.1, 0.0]), np.array([0.0, -0.1, 0.0])), support="right")
    frame = renderer.rgb_array(minimal)
    assert frame.shape == (H, W, 3)
    frame = renderer.rgb_array(
        dataclasses.replace(
            minimal,
            obstacles=[],
            required=[],
            text=[],
            goal=None,
            plan_com=np.zeros((0, 2)),
            com_trail=np.zeros((0, 2)),
        )
    )
    assert frame.shape == (H, W, 3)
    # obstacles without required distances, NaN poses (e.g. no certificate) and NaN gaps in a plan
    frame = renderer.rgb_array(
        dataclasses.replace(
            minimal,
            obstacles=[Circle((1.0, 0.0), 0.2), Circle((0.0, 1.0), 0.0)],
            certified=np.full(3, np.nan),
            plan_cop=np.array([[0.0, 0.0], [np.nan, np.nan], [0.3, 0.1]]),
        )
    )
    assert frame.shape == (H, W, 3)


def test_collided_tints_the_frame(renderer):
    ok = renderer.rgb_array(_scene())
    hit = renderer.rgb_array(_scene(collided=True))
    assert not np.array_equal(ok, hit)
    red = hit.astype(int)
    assert (red[..., 0] - red[..., 2]).mean() > (ok.astype(int)[..., 0] - ok.astype(int)[..., 2]).mean() + 5


def test_bad_scenes_are_refused(renderer):
    with pytest.raises(ValueError, match="support"):
        renderer.rgb_array(_scene(support="both"))
    with pytest.raises(ValueError, match="required"):
        renderer.rgb_array(_scene(obstacles=[Circle((1.0, 0.0), 0.2)], required=[0.5, 0.6]))


def test_closed_renderer_refuses(renderer):
    renderer.close()
    renderer.close()  # twice is fine
    with pytest.raises(RuntimeError, match="close"):
        renderer.rgb_array(_scene())


@pytest.fixture
def no_window_warning_pending(monkeypatch):
    """The once-per-process warning of Renderer.human, armed again for this test."""
    monkeypatch.setattr(rendering, "_warned_no_window", False)


def _no_window_warnings(record) -> list:
    return [w for w in record if issubclass(w.category, RuntimeWarning) and "no window" in str(w.message)]


def test_human_without_display_draws_off_screen_and_warns_once(renderer, monkeypatch, no_window_warning_pending):
    if not sys.platform.startswith("linux"):
        pytest.skip("the no-display check is for X11/Wayland")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    other = Renderer(W, H, view=2.0)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")  # count our own once-only logic, not Python's de-duplication
        assert renderer.human(_scene()) is None
        other.human(_scene())  # another renderer: still once per process
        renderer.human(_scene(collided=True))
    other.close()
    found = _no_window_warnings(record)
    assert len(found) == 1, [str(w.message) for w in record]
    assert "DISPLAY" in str(found[0].message) and "rgb_array" in str(found[0].message)
    assert renderer._window is None and set(plt.get_fignums()) == before  # no window opened
    # the frame was drawn, off-screen: the canvas holds the last scene
    drawn = np.asarray(renderer._canvas.buffer_rgba())[:, :, :3].copy()
    assert np.array_equal(drawn, renderer.rgb_array(_scene(collided=True)))


def test_human_with_non_gui_backend_draws_off_screen(renderer, monkeypatch, no_window_warning_pending):
    import matplotlib

    monkeypatch.setenv("DISPLAY", ":99")  # pretend there is a display; the backend check still finds no window
    monkeypatch.setattr(matplotlib, "get_backend", lambda *a, **k: "agg")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        renderer.human(_scene())
    found = _no_window_warnings(record)
    assert len(found) == 1 and "'agg'" in str(found[0].message)
    assert renderer._window is None


def test_frame_time():
    r = Renderer()
    scene = _scene(
        obstacles=[Circle((1.0, 0.5), 0.3, (0.1, 0.0)), Circle((2.0, -1.0), 0.5), Wall((0.0, -1.5), (0.0, 1.0))],
        required=[0.6, 0.8, 0.35],
        time=1.0,
        goal=np.array([2.5, 0.5]),
    )
    try:
        r.rgb_array(scene)
        cpu = []
        for _ in range(10):
            t0 = time.process_time()
            r.rgb_array(scene)
            cpu.append(time.process_time() - t0)
    finally:
        r.close()
    # the target is < 40 ms; CPU time with a wide margin so that a loaded machine does not fail it
    assert np.median(cpu) < 0.12


def test_human_reuses_one_window(renderer, monkeypatch):
    # no GUI here: drive human() through pyplot on Agg (show/pause only warn) to check the window logic
    import matplotlib.pyplot as plt

    was_interactive = plt.isinteractive()
    before = set(plt.get_fignums())
    monkeypatch.setattr(Renderer, "_pyplot", staticmethod(lambda: plt))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            renderer.human(_scene())
            window = renderer._window
            renderer.human(_scene(collided=True))
        assert renderer._window is window
        assert len(set(plt.get_fignums()) - before) == 1
        shown = np.asarray(renderer._image.get_array())
        assert shown.shape == (H, W, 3)
        assert np.array_equal(shown, renderer.rgb_array(_scene(collided=True)))
        renderer.close()
        assert set(plt.get_fignums()) == before
    finally:
        plt.interactive(was_interactive)


# --------------------------------------------------------------------------- what a frame tells apart
def _toe_mid(pose, grow: float = 0.0) -> np.ndarray:
    """Midpoint of the front edge of a foot outline at pose, grown by ``grow`` metres in length."""
    x, y, yaw = pose
    return np.array([x, y]) + 0.5 * (0.1372 + grow) * np.array([np.cos(yaw), np.sin(yaw)])


def test_proposal_and_certificate_in_different_colours_joined_when_apart():
    r = Renderer()  # the env's frame: 640 x 640, default view
    try:
        proposal, certified = np.array([0.3, -0.35, 0.0]), np.array([0.3, -0.12, 0.0])
        frame = r.rgb_array(_scene(proposal=proposal, certified=certified))
        grow = 5.0 * r._m_per_px  # both outlines are drawn a few pixels larger than a foot
        p_px, c_px = r.world_to_pixel(*_toe_mid(proposal, grow)), r.world_to_pixel(*_toe_mid(certified, grow))
        assert _near(frame, p_px, rendering.PROPOSAL_COLOUR) and not _near(frame, p_px, rendering.CERTIFIED_COLOUR)
        assert _near(frame, c_px, rendering.CERTIFIED_COLOUR) and not _near(frame, c_px, rendering.PROPOSAL_COLOUR)

        # along the front edges: the certificate's outline is solid, the proposal's dashed
        def edge(pose: np.ndarray, colour: str) -> float:
            toe = _toe_mid(pose, grow)
            rows = range(r.world_to_pixel(*(toe + [0.0, 0.025]))[0], r.world_to_pixel(*(toe - [0.0, 0.025]))[0] + 1)
            col = r.world_to_pixel(*toe)[1]
            return float(np.mean([_near(frame, (row, col), colour, 1) for row in rows]))

        assert edge(certified, rendering.CERTIFIED_COLOUR) == 1.0
        assert 0.2 < edge(proposal, rendering.PROPOSAL_COLOUR) < 0.9
        # 23 cm apart: an arrow from the proposal to the certificate
        assert _near(frame, r.world_to_pixel(0.3, -0.235), rendering.PROPOSAL_COLOUR)
        assert r._artists["correction"].get_visible()
        r.rgb_array(_scene(proposal=proposal, certified=proposal + np.array([0.005, 0.0, 0.0])))
        assert not r._artists["correction"].get_visible()  # within 1 cm: no arrow
    finally:
        r.close()


def test_person_told_apart_from_static_obstacle_with_arrow_and_predicted_path(renderer):
    static, person = Circle((1.0, 0.8), 0.3), Circle((1.0, -0.8), 0.3, velocity=(-0.3, 0.0))
    frame = renderer.rgb_array(_scene(obstacles=[static, person], required=[0.6, 0.6]))
    grey = _mean_colour(frame, renderer.world_to_pixel(1.0, 0.8))
    orange = _mean_colour(frame, renderer.world_to_pixel(1.0, -0.8 + 0.15))  # clear of the arrow
    assert max(grey) - min(grey) < 12  # static: grey
    assert orange[0] > orange[2] + 50  # person: orange
    assert np.linalg.norm(grey - orange) > 60
    # the velocity arrow (1 s) and the dashed predicted path (3 s), beyond the disc, in the person's edge colour
    assert _near(frame, renderer.world_to_pixel(1.0 - 0.2, -0.8), rendering.PERSON_EDGE)
    along = [renderer.world_to_pixel(1.0 - 0.3 * t, -0.8) for t in np.linspace(1.4, 2.9, 16)]
    hits = [_near(frame, rc, rendering.PERSON_EDGE, 1) for rc in along]
    assert 0.3 < np.mean(hits) < 1.0  # dashed
    assert not _near(frame, renderer.world_to_pixel(1.0 - 0.3 * 2.0, 0.8), rendering.PERSON_EDGE, 3)  # static: none


def test_env_frame_feet_at_least_30_px_and_layout_in_frame():
    env = gym.make("wpg_gym/SafeWalk2-v0", render_mode="rgb_array")
    try:
        env.reset(seed=3)
        frame = env.render()
        u = env.unwrapped
        r = u._renderer
        assert frame.shape == (640, 640, 3)
        foot = u.filter.feet.left
        heel, toe = (
            foot[:2] + s * 0.5 * u.robot.foot_length * np.array([np.cos(foot[2]), np.sin(foot[2])]) for s in (-1.0, 1.0)
        )
        assert np.hypot(*np.subtract(r.world_to_pixel(*toe), r.world_to_pixel(*heel))) >= 30
        boxes = r.layout()
        for name in ("view", "legend", "text"):
            top, left, bottom, right = boxes[name]
            assert 0 <= top < bottom <= 640 and 0 <= left < right <= 640, (name, boxes[name])
        view = boxes["view"]
        for name in ("legend", "text"):  # beside the view, so they never hide the robot
            top, left, bottom, right = boxes[name]
            assert bottom <= view[0] or top >= view[2], (name, boxes[name], view)
        # the legend is drawn: its strip holds the foot colours
        top, left, bottom, right = boxes["legend"]
        strip = frame[top:bottom, left:right].reshape(-1, 3).astype(float)
        for colour in (rendering.LEFT_COLOUR, rendering.PROPOSAL_COLOUR, rendering.PERSON_FACE):
            assert (np.linalg.norm(strip - _rgb(colour), axis=-1) < 40).any(), colour
    finally:
        env.close()


def test_goal_out_of_view_gets_an_arrow_at_the_edge(renderer):
    frame = renderer.rgb_array(_scene(goal=np.array([12.0, 0.0])))
    top, left, bottom, right = renderer.layout()["view"]
    gold = np.linalg.norm(frame.astype(float) - _rgb(rendering.GOAL_COLOUR), axis=-1) < 40
    cols = np.nonzero(gold[top:bottom, left:right].any(axis=0))[0]
    assert len(cols) and cols.min() > 0.8 * (right - left)  # at the right edge, towards the goal
    assert renderer._artists["goal_label"].get_text() == "goal 12.0 m"
    frame = renderer.rgb_array(_scene(goal=np.array([1.0, 0.2])))  # in view: the star, no arrow
    assert not renderer._artists["goal_arrow"].get_visible()
    assert _near(frame, renderer.world_to_pixel(1.0, 0.2), rendering.GOAL_COLOUR)


def test_legend_can_be_left_out_and_small_frames_without_room_are_refused():
    r = Renderer(160, 120, view=1.0, legend=False)
    try:
        r.rgb_array(_scene())
        assert "legend" not in r.layout()
    finally:
        r.close()
    with pytest.raises(ValueError, match="legend=False"):
        Renderer(160, 120)


def _safewalk2_frames(seed: int) -> tuple[list[np.ndarray], Any]:
    """A pinned SafeWalk2 layout (a person crossing ahead, a static circle): a few long strides, corrected."""
    env = gym.make("wpg_gym/SafeWalk2-v0", render_mode="rgb_array")
    try:
        env.reset(
            seed=seed, options={"obstacles": [(1.4, 0.75, 0.25), (1.3, -1.4, 0.25, 0.0, 0.3)], "goal": (3.5, 0.0)}
        )
        frames = []
        for _ in range(6):
            env.step(np.array([1.0, -1.0, 0.0], dtype=np.float32))
            frames.append(env.render())
        return frames, env.unwrapped
    finally:
        env.close()


def test_safewalk2_frame_shows_person_correction_and_is_deterministic():
    frames, u = _safewalk2_frames(0)
    again, _ = _safewalk2_frames(0)
    assert all(np.array_equal(a, b) for a, b in zip(frames, again))  # same episode, same pixels
    frame = frames[-1]
    report = u.last_report
    assert report.intervened and report.correction > 0.05  # the person is in the way: the filter corrected
    scene = u._scene()
    r = Renderer()  # the env's renderer is closed with it: draw the last scene again
    try:
        assert np.array_equal(r.rgb_array(scene), frame)
        grow = 5.0 * r._m_per_px
        assert _near(frame, r.world_to_pixel(*_toe_mid(scene.proposal, grow)), rendering.PROPOSAL_COLOUR)
        assert _near(frame, r.world_to_pixel(*_toe_mid(scene.certified, grow)), rendering.CERTIFIED_COLOUR)
        person = u.obstacles[1].position(scene.time)
        assert _mean_colour(frame, r.world_to_pixel(person[0] + 0.12, person[1]))[0] > 200  # orange, hatched
        static = _mean_colour(frame, r.world_to_pixel(1.4, 0.75))
        assert max(static) - min(static) < 12
    finally:
        r.close()


# --------------------------------------------------------------------------- a new obstacle kind
@dataclasses.dataclass(frozen=True)
class _Ellipse:
    """An obstacle kind neither renderer has heard of: it only describes its drawing."""

    center: tuple[float, float]
    a: float
    b: float
    kind: ClassVar[str] = "ellipse"

    @classmethod
    def from_spec(cls, spec: Any) -> _Ellipse:
        return cls(spec.center, spec.a, spec.b)

    def shape(self, t: float, required: float | None, centre: np.ndarray, reach: float) -> Shape:
        th = np.linspace(0.0, 2.0 * np.pi, 65)
        c = np.asarray(self.center, dtype=float)
        s = Shape(position=c, body=[c + np.column_stack([self.a * np.cos(th), self.b * np.sin(th)])])
        if required:
            s.required.append(c + np.column_stack([(self.a + required) * np.cos(th), (self.b + required) * np.sin(th)]))
        return s


def test_a_new_obstacle_kind_is_drawn_by_its_shape_alone(renderer, tmp_path, monkeypatch):
    ell = _Ellipse((1.0, 0.6), 0.5, 0.12)
    frame = renderer.rgb_array(_scene(obstacles=[ell], required=[0.3]))
    assert _grey(frame[renderer.world_to_pixel(1.4, 0.6)])  # inside the ellipse, beyond a circle of radius b
    assert not _grey(frame[renderer.world_to_pixel(1.0, 0.6 + 0.2)])  # above it: outside
    assert _near(frame, renderer.world_to_pixel(1.0, 0.6 + 0.12 + 0.3), rendering.REQUIRED_COLOUR, 3)

    from wpg_gym import obstacles, plotting

    monkeypatch.setitem(obstacles.KINDS, "ellipse", _Ellipse)
    n = 5
    walk = types.SimpleNamespace(
        com=np.zeros((n, 6)),
        cop=np.zeros((n, 2)),
        time=np.linspace(0.0, 0.4, n),
        lfoot=np.tile([0.0, 0.1, 0.0], (n, 1)),
        rfoot=np.tile([0.0, -0.1, 0.0], (n, 1)),
        landings=[],
        records=[],
    )
    png = plotting.plot_walk(walk, tmp_path / "walk.png", obstacles=[ell], required=[0.3])
    from matplotlib.image import imread

    img = 255.0 * imread(png)[..., :3]
    lavender = 255.0 * (1.0 - 0.35 * (1.0 - np.array(to_rgb(plotting.OBSTACLE_COLOUR))))  # its fill, alpha 0.35
    assert (np.linalg.norm(img - lavender, axis=-1) < 12).sum() > 500  # the ellipse's body is in the plot


def test_a_person_standing_still_is_drawn_as_a_person():
    """A person who stopped (at its goal) is drawn among the people, not as a static disc; a disc is static."""
    import numpy as np

    from wpg_gym.obstacles import Circle, Person

    still = Person.trusted((1.0, 2.0), 0.3, (0.0, 0.0), 0.0, (0.0, 0.0, 0.0), 0)
    assert still.shape(0.0, 0.6, np.zeros(2), 10.0).moving
    assert not Circle((1.0, 2.0), 0.3).shape(0.0, 0.6, np.zeros(2), 10.0).moving
