"""The README's 'Adding a task' and 'Adding an obstacle kind' examples work as printed."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from tests.conftest import CONFIGS
from wpg_gym.audit import trajectory_clearance
from wpg_gym.config import from_dict, load_config
from wpg_gym.mpc import WalkingMPC
from wpg_gym.tasks import TASKS

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def _block(marker: str) -> dict:
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if marker in b)
    ns: dict = {}
    exec(block, ns)
    return ns


def test_a_registered_task_is_named_in_a_config_and_holds():
    _block("class KeepCoMBehindLine")
    assert "KeepCoMBehindLine" in TASKS
    cfg = from_dict(
        {
            "hierarchy": [
                ["FootstepBounds", "CoPBounds", {"task": "KeepCoMBehindLine", "options": {"x_max": 0.2}}],
                ["CoMVelocity", "CoPVelocity", "CoPPosition"],
            ]
        }
    )
    res = WalkingMPC(cfg).run()
    assert res.ok.all()
    assert res.com_next[:, 0].max() <= 0.2 + 1e-9
    assert res.com_next[:, 0].max() > 0.19  # the line binds: the default walk goes to 0.263


def test_a_new_obstacle_kind_is_avoided_between_samples():
    Segment = _block("class Segment")["Segment"]
    cfg = load_config(CONFIGS / "dead_ahead.yaml")
    mpc = WalkingMPC(cfg)
    barrier = Segment((0.9, -1.0), (0.9, 1.0))
    mpc.set_obstacles([barrier])
    res = mpc.run(max_cycles=150)
    assert res.ok.all() and not res.fallback.any()
    req = mpc.required_distances()
    assert req == [0.35]
    _, between = trajectory_clearance(mpc.obstacles, req, res.time, res.com, res.cop, mpc.T, mpc.omega)
    assert between.min() >= -1e-9
    # it stops before the barrier: the required distance and the stop margin short of it
    assert 0.9 - 0.35 - 0.1 - 0.02 < res.com_next[-1, 0] < 0.9 - 0.35
    shape = barrier.shape(0.0, 0.35, np.zeros(2), 2.0)
    np.testing.assert_allclose(shape.lines[0], [[0.9, -1.0], [0.9, 1.0]])


def test_a_task_name_cannot_be_taken_twice():
    import pytest

    from wpg_gym.tasks import Task

    with pytest.raises(ValueError, match="task name 'CoPBounds' is already registered by wpg_gym.tasks.CoPBounds"):

        class Impostor(Task, name="CoPBounds"):  # another class under a registered name
            pass
