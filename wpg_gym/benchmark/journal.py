"""The benchmark's journal: every finished episode appended to ``OUT/journal.pkl``, so that a run resumes.

A long run (``wpg-gym bench --full``: hours) that is interrupted (Ctrl-C, a lost machine) keeps what it
made: the same command with the same ``--out`` loads the journal, runs only the episodes it lacks, and
writes the tables the uninterrupted run would have (``tests/test_bench_journal.py``). The journal's first
record is the run's identity (a digest of the code, episodes, seed, levels, policies, filters, step
limits); a journal of another run, or of other code, in that folder is refused, naming what differs,
rather than mixed in. A run that finishes deletes its journal: running the command again runs it again.
The records are pickles of :class:`~.episodes.EpisodeResult`, appended as episodes finish; a record cut
short by the interruption is dropped on loading.
"""

from __future__ import annotations

import hashlib
import pickle
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .episodes import EpisodeResult, EpisodeTask

__all__ = ["Journal", "JOURNAL_NAME", "run_identity", "task_key"]

JOURNAL_NAME = "journal.pkl"


def task_key(level: int, index: int, policy: str, filt: str) -> tuple[int, int, str, str]:
    return (int(level), int(index), str(policy), str(filt))


def code_digest() -> str:
    """A digest of the wpg_gym and agents sources: episodes made by other code are not resumed into a run."""
    import agents

    from .. import __file__ as root

    h = hashlib.sha1()
    for pkg in (Path(root).parent, Path(agents.__file__).parent):
        for p in sorted(pkg.rglob("*.py")):
            h.update(p.relative_to(pkg.parent).as_posix().encode())
            h.update(p.read_bytes())
    return h.hexdigest()[:16]


def run_identity(cfg: Any) -> dict[str, Any]:
    """What makes two runs' episodes the same: the code, their layouts, policies, filters and limits."""
    return {
        "code": code_digest(),
        "episodes": cfg.episodes,
        "seed": cfg.seed,
        "levels": list(cfg.levels),
        "policies": [(p.name, p.checkpoint, p.algo) for p in cfg.policies],
        "filters": list(cfg.filters),
        "max_steps": [cfg.steps_for(level) for level in cfg.levels],
        "crowd": [list(kv) for kv in cfg.crowd],
    }


class Journal:
    """The finished episodes of one run in ``folder`` (see the module docstring)."""

    def __init__(self, folder: Path, identity: dict[str, Any]) -> None:
        self.path = Path(folder) / JOURNAL_NAME
        self.identity = identity
        self.done: dict[tuple[int, int, str, str], EpisodeResult] = {}
        if self.path.exists():
            self._load()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "wb") as f:
                pickle.dump({"identity": identity}, f)

    def _load(self) -> None:
        records: list[Any] = []
        with open(self.path, "rb") as f:
            while True:
                try:
                    records.append(pickle.load(f))
                except EOFError:
                    break
                except (pickle.UnpicklingError, ValueError, AttributeError, IndexError):
                    break  # a record cut short by the interruption: the episodes before it are kept
        head = records[0] if records else None
        theirs = head.get("identity") if isinstance(head, dict) else None
        if theirs != self.identity:
            keys = sorted(k for k in self.identity if theirs is None or theirs.get(k) != self.identity[k])
            diff = [
                "the code (wpg_gym or agents changed)"
                if k == "code"
                else f"{k}: {theirs.get(k) if theirs else None!r} there, {self.identity[k]!r} now"
                for k in keys
            ]
            raise ValueError(
                f"--out {self.path.parent}: its {JOURNAL_NAME} is another run's (it differs in {'; '.join(diff)}); "
                f"give another --out, or delete {self.path} to start this run afresh"
            )
        for r in records[1:]:
            if isinstance(r, EpisodeResult):
                self.done[task_key(r.level, r.index, r.policy, r.filter)] = r
        # rewrite the file without a cut record, so that later appends follow whole ones
        with open(self.path, "wb") as f:
            pickle.dump({"identity": self.identity}, f)
            for r in self.done.values():
                pickle.dump(r, f)

    def missing(self, tasks: Sequence[EpisodeTask]) -> list[EpisodeTask]:
        """The tasks whose episode the journal does not hold."""
        return [t for t in tasks if task_key(t.layout.level, t.layout.index, t.policy.name, t.filter) not in self.done]

    def add(self, result: EpisodeResult) -> None:
        """Keep a finished episode (appended at once, flushed to disk)."""
        self.done[task_key(result.level, result.index, result.policy, result.filter)] = result
        with open(self.path, "ab") as f:
            pickle.dump(result, f)

    def close(self) -> None:
        """The run finished: its journal goes (a later run of the same command runs again)."""
        self.path.unlink(missing_ok=True)

    def results(self, tasks: Sequence[EpisodeTask]) -> list[EpisodeResult]:
        """The tasks' episodes, in the tasks' order."""
        return [self.done[task_key(t.layout.level, t.layout.index, t.policy.name, t.filter)] for t in tasks]
