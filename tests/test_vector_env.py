"""The native vector env (wpg_gym.envs.vector) and its stable-baselines3 adapter (agents.vec).

Each is compared with the reference it stands in for, on seeded rollouts: gym.make_vec's
SyncVectorEnv over gym.make envs, and SB3's DummyVecEnv (make_vec_env)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import wpg_gym  # noqa: F401
from wpg_gym.envs.vector import WalkVectorEnv


def _same(a, b, path="info") -> None:
    """Batched infos equal: the same keys, masks and values (NaN equal to NaN, object arrays element-wise)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{path}: keys {set(a) ^ set(b)}"
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and a.shape == b.shape, path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{path}[{i}]")
    elif isinstance(a, (np.ndarray, list, tuple, float, int, bool, np.number)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=path)
    else:
        assert a == b, path


def _same_step(a, b, act: np.ndarray) -> tuple:
    """One step of both vector envs with the same actions: the same obs, rewards, flags and infos (a's step)."""
    ra, rb = a.step(act), b.step(act)
    for x, y in zip(ra[:4], rb[:4], strict=True):
        np.testing.assert_array_equal(x, y)
    _same(ra[4], rb[4])
    return ra


def _pair(env_id: str, n: int, mode: AutoresetMode, steps: int, **kwargs):
    native = gym.make_vec(
        env_id, n, vectorization_mode="vector_entry_point", max_episode_steps=steps, autoreset_mode=mode, **kwargs
    )
    sync = gym.make_vec(
        env_id, n, vectorization_mode="sync", max_episode_steps=steps, vector_kwargs={"autoreset_mode": mode}, **kwargs
    )
    return native, sync


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_native_vector_env_equals_sync_vector_env(mode: AutoresetMode) -> None:
    """Seeded random actions, episodes cut at 4 steps so every robot autoresets: the same rollouts."""
    native, sync = _pair("wpg_gym/SafeWalk1-v0", 3, mode, 4)
    assert isinstance(native, WalkVectorEnv) and native.metadata["autoreset_mode"] == mode
    assert native.observation_space == sync.observation_space and native.action_space == sync.action_space
    oa, ia = native.reset(seed=3)
    ob, ib = sync.reset(seed=3)
    np.testing.assert_array_equal(oa, ob)
    _same(ia, ib)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(11):
        act = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
        ra = _same_step(native, sync, act)
        ended += int(ra[3].sum() + ra[2].sum())
    assert ended >= 6  # every robot's episode ended at least twice
    native.close()
    sync.close()


def test_native_vector_env_default_for_make_vec_and_crowd_levels() -> None:
    """make_vec with no mode gives the native env, on a crowd level too, and it equals the sync one."""
    env = gym.make_vec("wpg_gym/SafeWalk0-v0", 2)
    assert isinstance(env, WalkVectorEnv) and env.max_episode_steps == wpg_gym.MAX_EPISODE_STEPS
    env.close()
    native, sync = _pair("wpg_gym/SafeWalk3-v0", 2, AutoresetMode.NEXT_STEP, 3)
    oa, _ = native.reset(seed=1)
    ob, _ = sync.reset(seed=1)
    np.testing.assert_array_equal(oa, ob)
    for k in range(4):
        act = np.full((2, 3), 0.2 * k - 0.3, dtype=np.float32)
        _same_step(native, sync, act)


@pytest.mark.parametrize(
    "shards",
    [{"workers": 2}, {"workers": 2, "parent_share": True}, {"workers": 3, "parent_share": True}, {"threads": 2}],
)
def test_workers_and_threads_shard_the_robots_and_give_the_same_rollout(shards: dict) -> None:
    """Three robots over two worker processes, two or three shares with this process stepping the first
    (parent_share), or two threads, step as three in one (reset_mask, calls)."""
    one = gym.make_vec("wpg_gym/SafeWalk1-v0", 3, max_episode_steps=3)
    two = gym.make_vec("wpg_gym/SafeWalk1-v0", 3, max_episode_steps=3, **shards)
    try:
        oa, _ = one.reset(seed=8)
        ob, _ = two.reset(seed=8)
        np.testing.assert_array_equal(oa, ob)
        rng = np.random.default_rng(1)
        for _ in range(5):
            act = rng.uniform(-1, 1, (3, 3)).astype(np.float32)
            _same_step(one, two, act)
        mask = np.array([False, True, True])
        oa, ia = one.reset(seed=[None, 20, 21], options={"reset_mask": mask})
        ob, ib = two.reset(seed=[None, 20, 21], options={"reset_mask": mask})
        np.testing.assert_array_equal(oa, ob)
        _same(ia, ib)
        assert list(ia["_goal"]) == [False, True, True]
        assert two.get_attr("scene") == ("static",) * 3
        assert two.call("_goal_distance", indices=[2]) == one.call("_goal_distance", indices=[2])
        two.set_attr("render_view", [1.0, 2.0], indices=[0, 2])
        assert two.get_attr("render_view") == (1.0, 1.3, 2.0)
    finally:
        one.close()
        two.close()


def test_bad_settings_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec("wpg_gym/SafeWalk1-v0", 0)
    with pytest.raises(ValueError, match="workers: at most num_envs=2"):
        gym.make_vec("wpg_gym/SafeWalk1-v0", 2, workers=3)
    with pytest.raises(ValueError, match="threads: with workers=2 processes"):
        gym.make_vec("wpg_gym/SafeWalk1-v0", 4, workers=2, threads=2)
    with pytest.raises(ValueError, match="autoreset_mode"):
        gym.make_vec("wpg_gym/SafeWalk1-v0", 2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="safety_filter"):
        gym.make_vec("wpg_gym/SafeWalk1-v0", 2, safety_filter="magic")
    env = gym.make_vec("wpg_gym/SafeWalk1-v0", 2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions: expected shape \(2, 3\)"):
        env.step(np.zeros((3, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="seed: a list of num_envs=2"):
        env.reset(seed=[1, 2, 3])
    env.close()


def test_sb3_adapter_steps_as_dummy_vec_env() -> None:
    """agents.vec.NativeVecEnv (with workers) against SB3's DummyVecEnv: obs, rewards, dones, terminal obs."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.vec import make_native

    kwargs = {"safety_filter": "mpc", "max_episode_steps": 3}
    ref = make_vec_env("wpg_gym:wpg_gym/SafeWalk1-v0", n_envs=2, seed=5, vec_env_cls=DummyVecEnv, env_kwargs=kwargs)
    nat = make_native("wpg_gym/SafeWalk1-v0", 2, 5, workers=2, **kwargs)
    try:
        np.testing.assert_array_equal(nat.reset(), ref.reset())
        rng = np.random.default_rng(2)
        dones = 0
        for _ in range(7):
            act = rng.uniform(-1, 1, (2, 3)).astype(np.float32)
            oa, ra, da, ia = nat.step(act)
            ob, rb, db, ib = ref.step(act)
            np.testing.assert_array_equal(oa, ob)
            np.testing.assert_array_equal(ra, rb)
            np.testing.assert_array_equal(da, db)
            for x, y in zip(ia, ib, strict=True):
                assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"]
                assert ("terminal_observation" in x) == ("terminal_observation" in y)
                if "terminal_observation" in x:
                    np.testing.assert_array_equal(x["terminal_observation"], y["terminal_observation"])
                    assert x["episode"]["r"] == pytest.approx(y["episode"]["r"], abs=1e-6)  # Monitor rounds to 1e-6
                    assert x["episode"]["l"] == y["episode"]["l"]
                assert x["filter"] == y["filter"]
            dones += int(da.sum())
        assert dones >= 4
        assert nat.env_method("_goal_distance", indices=1) == ref.env_method("_goal_distance", indices=1)
    finally:
        nat.close()
        ref.close()


@pytest.mark.parametrize("shards", [{}, {"workers": 2}, {"workers": 2, "parent_share": True}])
def test_errors_are_the_same_whatever_the_sharding_and_leave_the_env_usable(shards: dict) -> None:
    """A bad action is refused, naming the robot, before any robot steps; step before reset, a disabled
    autoreset and a closed env are refused alike with and without worker processes."""
    ref = gym.make_vec("wpg_gym/SafeWalk1-v0", 4)
    env = gym.make_vec("wpg_gym/SafeWalk1-v0", 4, **shards)
    try:
        with pytest.raises(gym.error.ResetNeeded):
            env.step(np.zeros((4, 3), dtype=np.float32))
        np.testing.assert_array_equal(env.reset(seed=2)[0], ref.reset(seed=2)[0])
        bad = np.zeros((4, 3), dtype=np.float32)
        bad[3, 1] = np.nan
        with pytest.raises(ValueError, match=r"robot 3: action\[1\]"):
            env.step(bad)
        act = np.full((4, 3), 0.3, dtype=np.float32)
        for _ in range(2):  # no robot stepped on the refused action: the rollouts still agree
            np.testing.assert_array_equal(env.step(act)[0], ref.step(act)[0])
    finally:
        env.close()
        ref.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.step(act)
    env = gym.make_vec("wpg_gym/SafeWalk1-v0", 4, autoreset_mode="disabled", max_episode_steps=1, **shards)
    try:
        env.reset(seed=0)
        env.step(act)  # every episode ends (the time limit)
        env.reset(options={"reset_mask": np.array([True, True, False, True])})
        with pytest.raises(RuntimeError, match="robot 2: it ended its episode"):
            env.step(act)
        env.reset(seed=0)  # every robot again (the failed step left them out of step)
        env.step(act)
        env.reset(options={"reset_mask": np.array([False, True, True, True])})  # robot 0: this process's share
        with pytest.raises(RuntimeError, match="robot 0: it ended its episode"):
            env.step(act)
    finally:
        env.close()


def test_parent_share_steps_one_share_in_this_process() -> None:
    """workers=K: K worker processes step the robots (the default), or, with parent_share, this process steps
    the first share and K - 1 worker processes the others; parent_share must be a boolean."""
    import multiprocessing as mp

    before = len(mp.active_children())
    for parent_share, processes in ((True, 1), (False, 2)):
        env = gym.make_vec("wpg_gym/SafeWalk1-v0", 4, workers=2, parent_share=parent_share)
        try:
            assert len(mp.active_children()) - before == processes
            assert env.parent_share is parent_share
        finally:
            env.close()
    with pytest.raises(ValueError, match="parent_share"):
        gym.make_vec("wpg_gym/SafeWalk1-v0", 4, workers=2, parent_share="yes")


def test_batched_infos_are_add_infos_fold():
    """batch_infos gives what VectorEnv._add_info gives robot by robot: the same keys in the same order, masks,
    dtypes and values, on a vector env's real infos (episodes ending, so the keys differ on some steps) and on
    infos whose keys or nesting differ between robots."""
    from wpg_gym.envs.infos import batch_infos

    env = gym.make_vec("wpg_gym/SafeWalk1-v0", 3, vectorization_mode="vector_entry_point", max_episode_steps=3)
    env.reset(seed=0)
    env.action_space.seed(0)
    raw = []
    real_step = env._stepping

    def stepping(cmd, actions):
        out = real_step(cmd, actions)
        raw.append([r[4] for r in out])
        return out

    env._stepping = stepping
    for _ in range(7):
        env.step(env.action_space.sample())
    made = [  # three robots each, as the env has
        [{"a": 1, "b": {"c": 2.5}}, {"a": 2, "b": {"c": 1}}, {"a": 3.9, "b": {"c": True}}],
        [{"a": 1, "b": {"c": 2.5}}, {"a": 2.7, "b": {"c": 1, "d": 2}}, {"a": 0, "b": {"d": 1}}],
        [{"a": 1}, {"b": np.zeros(2), "a": True}, {}],
        [{"x": None, "final_obs": np.ones(2)}, {"x": [1, 2], "final_obs": np.zeros(2)}, {"x": "s", "final_obs": 1}],
    ]

    def fold(infos):
        out = {}
        for i, info in enumerate(infos):
            out = env._add_info(out, info, i)
        return out

    def same(a, b, path="info"):
        assert list(a) == list(b), path  # the same keys, in the same order
        for k in a:
            x, y = a[k], b[k]
            if isinstance(x, dict):
                same(x, y, f"{path}.{k}")
            else:
                assert x.dtype == y.dtype and x.shape == y.shape, f"{path}.{k}"
                if x.dtype == object:
                    assert all(np.array_equal(p, q) if p is not None else q is None for p, q in zip(x, y)), k
                else:
                    np.testing.assert_array_equal(x, y, err_msg=f"{path}.{k}")

    for infos in raw + made:
        same(batch_infos(infos, env._add_info), fold(infos))
    assert any(tuple(r[0]) != tuple(r[1]) or len(r[0]) != len(raw[0][0]) for r in raw)  # some steps' keys differ
    env.close()


@pytest.mark.parametrize("cmd", ["step", "reset"])
def test_an_interrupted_step_or_reset_leaves_no_reply_behind(cmd: str) -> None:
    """A Ctrl-C (KeyboardInterrupt) in the middle of a step or a reset, here raised in this process's share
    while the worker does its own: the robots are out of step until a reset, and the worker's late reply is
    not taken for the next command's (the rollout after the reset equals a fresh env's)."""
    ref = gym.make_vec("wpg_gym/SafeWalk1-v0", 4)
    env = gym.make_vec("wpg_gym/SafeWalk1-v0", 4, workers=2, parent_share=True)
    act = np.full((4, 3), 0.2, dtype=np.float32)
    try:
        env.reset(seed=3)
        share = env.unwrapped._locals[0]

        def interrupted(*args):
            raise KeyboardInterrupt

        setattr(share, cmd, interrupted)
        with pytest.raises(KeyboardInterrupt):
            env.step(act) if cmd == "step" else env.reset(seed=4)
        delattr(share, cmd)  # the class's method again
        with pytest.raises(RuntimeError, match=f"out of step.*{'robot step' if cmd == 'step' else 'reset'} failed"):
            env.step(act)
        np.testing.assert_array_equal(env.reset(seed=5)[0], ref.reset(seed=5)[0])
        for _ in range(2):
            np.testing.assert_array_equal(env.step(act)[0], ref.step(act)[0])
    finally:
        env.close()
        ref.close()


class _Interrupting:
    """A worker's pipe whose next send or recv is followed by a Ctrl-C (KeyboardInterrupt) once it returns."""

    def __init__(self, conn) -> None:
        self.conn, self.armed = conn, None

    def send(self, obj) -> None:
        self.conn.send(obj)
        if self.armed == "send":
            self.armed = None
            raise KeyboardInterrupt

    def recv(self):
        obj = self.conn.recv()
        if self.armed == "recv":
            self.armed = None
            raise KeyboardInterrupt
        return obj

    def poll(self, timeout=None) -> bool:
        return self.conn.poll(timeout)

    def close(self) -> None:
        self.conn.close()


@pytest.mark.parametrize("where", ["send", "recv"])
def test_a_reply_left_by_an_interrupt_is_never_taken_for_the_next_one(where: str) -> None:
    """A Ctrl-C right after a command went to a worker (its reply then comes late) or right after its reply was
    read (lost): the next reset gets its own reply (the rollout equals a fresh env's), and close does not wait
    for a reply that will never come."""
    ref = gym.make_vec("wpg_gym/SafeWalk1-v0", 4)
    env = gym.make_vec("wpg_gym/SafeWalk1-v0", 4, workers=2)
    act = np.full((4, 3), 0.2, dtype=np.float32)
    try:
        env.reset(seed=3)
        remote = env.unwrapped._remotes[1]
        remote.conn = _Interrupting(remote.conn)
        remote.conn.armed = where
        with pytest.raises(KeyboardInterrupt):
            env.reset(seed=4)
        np.testing.assert_array_equal(env.reset(seed=5)[0], ref.reset(seed=5)[0])
        for _ in range(2):
            np.testing.assert_array_equal(env.step(act)[0], ref.step(act)[0])
        remote.conn.armed = where
        with pytest.raises(KeyboardInterrupt):
            env.step(act)
    finally:
        env.close()  # returns: each reply is matched to its command by number
        ref.close()


def test_a_ctrl_c_waits_for_the_whole_message() -> None:
    """Inside vector._whole_messages a SIGINT is held back, then raised as Python would (KeyboardInterrupt)."""
    import os
    import signal

    from wpg_gym.envs.vector import _whole_messages

    reached = []
    with pytest.raises(KeyboardInterrupt):
        with _whole_messages():
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):  # signal handlers run between bytecodes: the handler has had its chance
                pass
            reached.append(True)
    assert reached == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler put back
