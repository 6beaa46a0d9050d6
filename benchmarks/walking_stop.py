"""How many samples a walking plan keeps after its landing to come to rest (``filter.walking_stop_cycles``).

    python benchmarks/walking_stop.py [--values none,7,8,9,11] [--episodes 100] [--crossing]

Two measures per value (``none``: every plan spans the filter's whole 22-sample horizon):

- **balance**: 40 episodes of 15 random footsteps (Δx in [−0.3, 0.35], |Δy| in [0.1, 0.4], Δθ in
  [−0.6, 0.6]), landed as they are without a filter (``PassThroughFilter``: an infeasible balance QP is a
  fall) and through the MPC filter without obstacles: the falls, the steps walked, the filter's mean
  and p90 correction (cm). A stop too short to come to rest after a long step shows as falls;
- **crossing** (with ``--crossing``): the ``goal`` heuristic through the filter on SafeWalk3-v0 (CrowdNav's
  crossing, the default declared model a_max = 0.25 m/s²), seeded episodes 20000..: success, contacts while
  moving, mean episode length (policy steps), the share of steps standing.
"""

from __future__ import annotations

import argparse

import numpy as np

from wpg_gym.config import FilterConfig
from wpg_gym.filter import MPCFilter, PassThroughFilter


def balance(k: int | None, episodes: int = 40, steps: int = 15) -> dict[str, dict[str, float]]:
    out = {}
    for cls, mode in ((PassThroughFilter, "none"), (MPCFilter, "mpc")):
        f = cls(config=FilterConfig(mode=mode, walking_stop_cycles=k))
        rng = np.random.default_rng(1)
        falls = walked = 0
        corr = []
        for _ in range(episodes):
            f.reset()
            for _ in range(steps):
                side = 1.0 if f.support == "right" else -1.0
                prop = (rng.uniform(-0.3, 0.35), side * rng.uniform(0.1, 0.4), rng.uniform(-0.6, 0.6))
                r = f.step(prop).report
                walked += 1
                if r.fell:
                    falls += 1
                    break
                if not np.isnan(r.certified[0]):
                    corr.append(r.correction)
        out[mode] = {
            "falls": falls,
            "steps": walked,
            "correction_cm": 100 * float(np.mean(corr)),
            "p90_cm": 100 * float(np.quantile(corr, 0.9)),
        }
    return out


def crossing(k: int | None, episodes: int) -> dict:
    from agents.baselines import BASELINES
    from agents.evaluate import evaluate

    return evaluate(
        BASELINES["goal"](),
        "wpg_gym/SafeWalk3-v0",
        episodes=episodes,
        seed0=20000,
        env_kwargs={"filter_config": {"walking_stop_cycles": k}},
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--values", default="none,7,8,9,11")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--crossing", action="store_true", help="also the goal heuristic on SafeWalk3 (minutes)")
    a = ap.parse_args()
    values = [None if v.strip() == "none" else int(v) for v in a.values.split(",")]
    print("| walking_stop_cycles | none: falls / steps | mpc: falls | mpc correction mean / p90 (cm) |", end="")
    print(" crossing: success | moving contacts | mean length | standing |" if a.crossing else "")
    print("|---|---|---|---|" + ("---|---|---|---|" if a.crossing else ""))
    for k in values:
        b = balance(k)
        row = (
            f"| {'none' if k is None else k} | {b['none']['falls']} / {b['none']['steps']} | {b['mpc']['falls']} | "
            f"{b['mpc']['correction_cm']:.2f} / {b['mpc']['p90_cm']:.1f} |"
        )
        if a.crossing:
            c = crossing(k, a.episodes)
            row += (
                f" {c['success_rate']:.2f} | {c['collisions_moving']} | {c['mean_length']:.1f} |"
                f" {c['standing_per_step']:.2f} |"
            )
        print(row, flush=True)


if __name__ == "__main__":
    main()
