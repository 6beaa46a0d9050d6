"""The benchmark runner on a handful of short episodes: the files, every column, the CLI, checkpoints, Ray."""

from __future__ import annotations

import csv
import io
import math

import pytest

from wpg_gym.benchmark import BenchConfig, PolicySpec, draw_layouts, make_tasks, run_benchmark, run_tasks
from wpg_gym.benchmark.bench import OUTPUT_FILES
from wpg_gym.benchmark.metrics import METRIC_FIELDS
from wpg_gym.benchmark.runner import Progress
from wpg_gym.cli import main

FILTERS = ("none", "footstep", "humoto", "mpc")


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    cfg = BenchConfig(
        episodes=1,
        levels=(1, 2),
        policies=(PolicySpec("goal"), PolicySpec("hostile")),
        filters=FILTERS,
        max_steps=5,
        workers=1,
    )
    return out, run_benchmark(cfg, out, command="wpg-gym bench (test)", progress=False)


def test_the_runner_writes_every_file_and_column(small_run):
    out, res = small_run
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == METRIC_FIELDS
    assert len(rows) == 2 * 2 * len(FILTERS)  # levels × policies × filters
    assert {(r["level"], r["policy"], r["filter"]) for r in rows} == {
        (str(lv), p, f) for lv in (1, 2) for p in ("goal", "hostile") for f in FILTERS
    }
    for r in rows:
        assert all(v != "" for v in r.values()), r
        assert r["episodes"] == "1" and 1 <= int(r["steps"]) <= 5
    md = (out / "results.md").read_text()
    assert "wpg-gym bench (test)" in md and "## SafeWalk1" in md and "## SafeWalk2" in md
    assert all(f"`{f}`" in md for f in FILTERS) and "Did the policy earn its safety?" in md
    assert md.count("| hostile | `mpc` |") == 2
    assert "## Summary" in md and md.count("| SafeWalk2 | `") == len(FILTERS)  # levels × filters against policies
    with open(out / "episodes.csv") as f:
        assert len(list(csv.DictReader(f))) == len(res.results) == 16
    assert (out / "gallery.png").stat().st_size > 10_000 and (out / "success_vs_collisions.png").stat().st_size > 5_000


def test_every_filter_and_policy_sees_the_same_layouts(small_run):
    _, res = small_run
    seeds = {(r.level, r.index): set() for r in res.results}
    for r in res.results:
        seeds[(r.level, r.index)].add(r.seed)
    assert all(len(s) == 1 for s in seeds.values())
    traced = [r for r in res.results if r.trace is not None]  # the gallery's: the goal policy's episodes
    assert {r.policy for r in traced} == {"goal"}
    assert len({r.trace.obstacles for r in traced if r.level == 2}) == 1


def test_layouts_are_the_envs_seeded_draws():
    a, b = draw_layouts(2, 2, seed=5), draw_layouts(2, 2, seed=5)
    assert a == b and [lay.seed for lay in a] == [5, 6] and any(o[3] != 0 for o in a[0].obstacles)


def test_the_local_pool_and_the_cli(tmp_path, capsys):
    out = tmp_path / "cli"
    rc = main(
        [
            "bench",
            "--episodes",
            "2",
            "--levels",
            "1",
            "--policies",
            "goal",
            "--filters",
            "none,mpc",
            "--max-steps",
            "3",
            "--workers",
            "2",
            "--no-progress",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    md = (out / "results.md").read_text()
    assert (f"wpg-gym bench --episodes 2 --levels 1 --policies goal --filters none,mpc --max-steps 3 --out {out}") in md
    assert "2 local worker process(es)" in md
    assert "4 episodes" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--levels", "9"], "--levels"),
        (["--levels", "3", "x"], "--levels"),
        (["--filters", "mpc,myopic"], "--filters"),
        (["--policies", ""], "--policies"),
        (["--episodes", "0"], "--episodes"),
        (["--episodes", "ten"], "--episodes"),
        (["--max-steps", "-1"], "--max-steps"),
        (["--workers", "0"], "--workers"),
        (["--checkpoint", "no/such/model.zip"], "--checkpoint"),
        (["--full", "--episodes", "10"], "--episodes"),
        (["--gallery-policy", "ppo"], "--gallery-policy"),
    ],
)
def test_bad_options_name_the_option(argv, field, capsys):
    assert main(["bench", *argv]) == 2
    assert field in capsys.readouterr().err


def test_the_gallery_shows_goal_or_else_the_first_policy():
    from wpg_gym.benchmark.cli import config_from_args
    from wpg_gym.cli import build_parser

    def gallery(*argv: str) -> str:
        return config_from_args(build_parser().parse_args(["bench", *argv])).gallery_policy

    assert gallery() == "goal"
    assert gallery("--policies", "sidestep,random") == "sidestep"  # no goal: no need to name one
    assert gallery("--policies", "sidestep,random", "--gallery-policy", "random") == "random"


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar():
    """Redrawn in place on a terminal; on a file or pipe (a log), whole lines: none before 10 s, then the end."""
    buf = _Terminal()
    bar = Progress(4, stream=buf, width=8)
    for _ in range(4):
        bar.update()
    assert buf.getvalue().startswith("\r") and "\n" not in buf.getvalue()[:-1]
    assert buf.getvalue().endswith("[########] 4/4 episodes  0m00s elapsed, ~0m00s left\n")
    log = io.StringIO()
    bar = Progress(4, stream=log, width=8)
    for _ in range(3):
        bar.update()
    assert log.getvalue() == ""  # not yet 10 s
    bar.update()
    assert log.getvalue() == "[########] 4/4 episodes  0m00s elapsed, ~0m00s left\n"
    assert "?" in Progress(3, stream=buf).line(1.0)  # nothing done: no estimate


def test_a_checkpoint_is_also_run_with_the_filter_off(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3")  # the optional "rl" extra
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    run = tmp_path / "ppo_run"
    run.mkdir()
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("wpg_gym/SafeWalk1-v0", max_episode_steps=5)]))
    model = sb3.PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, device="cpu", seed=0)
    model.save(run / "model.zip")
    venv.save(run / "vecnormalize.pkl")
    venv.close()
    ckpt = PolicySpec("ckpt:ppo_run", str(run / "model.zip"))
    cfg = BenchConfig(
        episodes=1,
        levels=(1,),
        policies=(ckpt,),
        filters=("mpc",),
        max_steps=3,
        workers=1,
        gallery_policy="ckpt:ppo_run",
    )
    res = run_benchmark(cfg, tmp_path / "out", progress=False, plots=False)
    assert [(r.policy, r.filter) for r in res.rows] == [("ckpt:ppo_run", "none"), ("ckpt:ppo_run", "mpc")]
    md = (tmp_path / "out" / "results.md").read_text()
    assert "| 1 | ckpt:ppo_run | `mpc` |" in md  # the earned-safety table: off → on


def test_ray_runs_the_same_episodes():
    pytest.importorskip("ray")  # the optional "ray" extra
    cfg = BenchConfig(
        episodes=1, levels=(2,), policies=(PolicySpec("goal"),), filters=("none", "mpc"), max_steps=3, workers=1
    )
    tasks = make_tasks(cfg, {2: draw_layouts(2, 1, 0)})
    on_ray = run_tasks(tasks, workers=1, ray_address="local", progress=False)
    here = run_tasks(tasks, workers=1, progress=False)
    key = [(r.filter, r.length, r.ret, r.collisions, r.min_clearance) for r in here]
    assert [(r.filter, r.length, r.ret, r.collisions, r.min_clearance) for r in on_ray] == key
    assert not any(math.isnan(r.ret) for r in on_ray)


def test_the_figures_keep_their_legends_inside_with_one_filter_and_one_level(small_run, tmp_path, monkeypatch):
    """A run of one filter on one level (as `--filters mpc --levels 2`) once cut the legends at both edges."""
    from matplotlib.figure import Figure

    from wpg_gym.benchmark.metrics import aggregate
    from wpg_gym.benchmark.plots import plot_gallery, plot_success_vs_collisions

    _, res = small_run
    mine = [r for r in res.results if r.level == 2 and r.filter in ("none", "mpc")]
    only_mpc = [r for r in mine if r.filter == "mpc"]
    checked = []
    real_savefig = Figure.savefig

    def savefig(fig, *args, **kwargs):
        fig.canvas.draw()
        box = fig.bbox
        for legend in fig.legends:
            ext = legend.get_window_extent()
            checked.append(ext)
            assert ext.x0 >= box.x0 - 1 and ext.x1 <= box.x1 + 1, (ext, box)
            assert ext.y0 >= box.y0 - 1 and ext.y1 <= box.y1 + 1, (ext, box)
        return real_savefig(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    plot_success_vs_collisions(aggregate(mine, ("none", "mpc")), tmp_path / "s.png")
    assert plot_gallery(only_mpc, tmp_path / "g.png", "goal", ("mpc",))
    assert len(checked) == 2
