"""wpg-gym: learning safe biped navigation.

An RL policy proposes footsteps; a walking pattern generator (HuMoTo's
wpg04 MPC with collision-avoidance constraints) certifies each proposal,
landing the nearest footstep from which the robot stays balanced and clear
of obstacles.

Importing the package registers the Gymnasium environments:

- ``wpg_gym/SafeWalk0-v0``: walk to a goal, no obstacles;
- ``wpg_gym/SafeWalk1-v0``: static obstacles;
- ``wpg_gym/SafeWalk2-v0``: static obstacles and people walking across;
- ``wpg_gym/SafeWalk3-v0``: CrowdNav's circle crossing, 5 ORCA people at 0.5–1.5 m/s;
- ``wpg_gym/SafeWalk4-v0``: a walled room with static obstacles and a crowd (0.2 people per m²).

Each takes ``safety_filter="mpc"`` (default) or ``"none"``; the crowd levels also ``crowd=`` (CrowdConfig).
"""

from __future__ import annotations

from . import compiled  # noqa: F401  (registers WalkingMPC's default engine; numba loads when one is made)

__version__ = "0.1.0"

ENV_IDS = ("wpg_gym/SafeWalk0-v0", "wpg_gym/SafeWalk1-v0", "wpg_gym/SafeWalk2-v0")
#: the crowd levels (wpg_gym.envs.crowd_walk)
CROWD_ENV_IDS = ("wpg_gym/SafeWalk3-v0", "wpg_gym/SafeWalk4-v0")
#: policy steps per episode before truncation
MAX_EPISODE_STEPS = 120
#: the crowd levels' goals lie further (8 m across the circle): 200 policy steps (160 s)
CROWD_EPISODE_STEPS = 200


def _register() -> None:
    from gymnasium.envs.registration import register, registry

    envs = {
        "wpg_gym/SafeWalk0-v0": ("safe_walk:SafeWalkEnv", {"scene": "empty"}, MAX_EPISODE_STEPS),
        "wpg_gym/SafeWalk1-v0": ("safe_walk:SafeWalkEnv", {"scene": "static"}, MAX_EPISODE_STEPS),
        "wpg_gym/SafeWalk2-v0": ("safe_walk:SafeWalkEnv", {"scene": "crowd"}, MAX_EPISODE_STEPS),
        # CrowdNav's setting: the robot invisible to ORCA people who change velocity at once
        "wpg_gym/SafeWalk3-v0": (
            "crowd_walk:CrowdWalkEnv",
            {  # the level's crowd: a user's crowd={...} is applied over it (CrowdWalkEnv's level)
                "scene": "crossing",
                "level": {"n_people": (5, 5), "density": None, "robot_visible": False, "people_max_accel": None},
            },
            CROWD_EPISODE_STEPS,
        ),
        "wpg_gym/SafeWalk4-v0": ("crowd_walk:CrowdWalkEnv", {"scene": "room"}, CROWD_EPISODE_STEPS),
    }
    for env_id, (entry, kwargs, steps) in envs.items():
        if env_id not in registry:
            # gym.make_vec(env_id, N) gives the native vector env (wpg_gym.envs.vector): N robots, one object
            vector = "wpg_gym.envs.vector:" + ("crowd_walk_vector" if entry.startswith("crowd") else "safe_walk_vector")
            register(
                id=env_id,
                entry_point="wpg_gym.envs." + entry,
                vector_entry_point=vector,
                kwargs=kwargs,
                max_episode_steps=steps,
            )


_register()
