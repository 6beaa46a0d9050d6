"""The top-down renderer: frames are drawn, deterministic, and put things where they belong."""

from __future__ import annotations

import dataclasses
import sys
import time
import warnings

import numpy as np
import pytest

from wpg_gym import rendering
from wpg_gym.geometry import foot_polygon
from wpg_gym.obstacles import Circle, Wall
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
    from matplotlib.colors import to_rgb

    return 255.0 * np.array(to_rgb(colour))


def _near(frame: np.ndarray, rc: tuple[int, int], colour: str, radius: int = 2, tol: float = 60.0) -> bool:
    """Whether a pixel within ``radius`` of (row, col) has about the given colour (an outline of a few px)."""
    r, c = rc
    patch = frame[max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1].astype(float)
    return bool((np.linalg.norm(patch - _rgb(colour), axis=-1) < tol).any())


def _mean_colour(frame: np.ndarray, rc: tuple[int, int], radius: int = 4) -> np.ndarray:
    r, c = rc
    return frame[r - radius:r + radius + 1, c - radius:c + radius + 1].reshape(-1, 3).astype(float).mean(axis=0)


@pytest.fixture
def renderer():
    r = Renderer(W, H, view=2.0)
    yield r
    r.close()


def test_frame_shape_dtype_and_content(renderer):
    frame = renderer.rgb_array(_scene(goal=np.array([1.0, 0.5]), obstacles=[Circle((1.0, -0.8), 0.3)],
                                      required=[0.7]))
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
        frame = r.rgb_array(_scene(proposal=None, certified=None, plan_com=None, plan_cop=None, com=None,
                                   com_trail=None, text=()))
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
    a = _scene(obstacles=[Circle((1.0, 0.5), 0.3, (0.1, 0.0)), Wall((0.0, -1.2), (0.0, 1.0))],
               required=[0.6, 0.35], time=1.5, goal=np.array([1.5, 0.0]), collided=True)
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
    frame = renderer.rgb_array(dataclasses.replace(minimal, obstacles=[], required=[], text=[], goal=None,
                                                   plan_com=np.zeros((0, 2)), com_trail=np.zeros((0, 2))))
    assert frame.shape == (H, W, 3)
    # obstacles without required distances, NaN poses (e.g. no certificate) and NaN gaps in a plan
    frame = renderer.rgb_array(dataclasses.replace(
        minimal, obstacles=[Circle((1.0, 0.0), 0.2), Circle((0.0, 1.0), 0.0)], certified=np.full(3, np.nan),
        plan_cop=np.array([[0.0, 0.0], [np.nan, np.nan], [0.3, 0.1]])))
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
    scene = _scene(obstacles=[Circle((1.0, 0.5), 0.3, (0.1, 0.0)), Circle((2.0, -1.0), 0.5),
                              Wall((0.0, -1.5), (0.0, 1.0))], required=[0.6, 0.8, 0.35], time=1.0,
                   goal=np.array([2.5, 0.5]))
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

