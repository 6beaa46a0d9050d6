"""The benchmark's journal: an interrupted run resumes to the tables an uninterrupted one writes."""

from __future__ import annotations

import csv
import pickle

import pytest

from wpg_gym.benchmark import BenchConfig, PolicySpec, run_benchmark
from wpg_gym.benchmark import runner as runner_mod
from wpg_gym.benchmark.journal import JOURNAL_NAME
from wpg_gym.cli import main

#: the columns that are wall-clock measures (they differ between any two runs)
TIMING = ("compute_ms", "wall", "steps_per_s")

CFG = BenchConfig(
    episodes=2,
    levels=(1,),
    policies=(PolicySpec("goal"), PolicySpec("random")),
    filters=("none", "mpc"),
    max_steps=4,
    workers=1,
)


def _table(path) -> list[dict[str, str]]:
    with open(path) as f:
        return [{k: v for k, v in row.items() if not k.startswith(TIMING)} for row in csv.DictReader(f)]


def test_an_interrupted_run_resumes_to_the_same_tables(tmp_path, monkeypatch, capsys):
    whole = tmp_path / "whole"
    run_benchmark(CFG, whole, progress=False, plots=False)
    assert not (whole / JOURNAL_NAME).exists()  # a finished run leaves no journal

    cut = tmp_path / "cut"
    real = runner_mod.run_episode
    calls = []

    def stop_after_three(task):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(task)
        return real(task)

    monkeypatch.setattr(runner_mod, "run_episode", stop_after_three)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(CFG, cut, progress=False, plots=False)
    with open(cut / JOURNAL_NAME, "rb") as f:
        records = []
        while True:
            try:
                records.append(pickle.load(f))
            except EOFError:
                break
    assert len(records) == 1 + 3  # the identity and the three finished episodes

    ran = []
    monkeypatch.setattr(runner_mod, "run_episode", lambda task: ran.append(task) or real(task))
    out = run_benchmark(CFG, cut, progress=False, plots=False)
    assert len(ran) == 8 - 3 and out.resumed == 3  # only the missing episodes ran
    assert "resuming" in capsys.readouterr().err
    assert _table(cut / "results.csv") == _table(whole / "results.csv")
    assert _table(cut / "episodes.csv") == _table(whole / "episodes.csv")
    assert not (cut / JOURNAL_NAME).exists()


def test_a_journal_of_another_run_is_refused_by_name(tmp_path, monkeypatch, capsys):
    out = tmp_path / "b"
    real = runner_mod.run_episode

    def stop(task):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner_mod, "run_episode", stop)
    args = ["bench", "--episodes", "2", "--levels", "1", "--policies", "goal", "--filters", "mpc", "--max-steps", "3"]
    args += ["--workers", "1", "--no-progress", "--no-plots", "--out", str(out)]
    assert main(args) == 130
    assert "the same command resumes" in capsys.readouterr().err
    monkeypatch.setattr(runner_mod, "run_episode", real)
    assert main([*args[:2], "3", *args[3:]]) == 2  # 3 episodes: another run
    err = capsys.readouterr().err
    assert "journal.pkl is another run's" in err and "episodes: 2 there, 3 now" in err
    assert main(args) == 0  # the same command resumes and finishes
