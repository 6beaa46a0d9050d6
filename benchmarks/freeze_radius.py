"""The freeze radius per declared model: how near a standing person a standing robot can still step.

    python benchmarks/freeze_radius.py [--models none,0.05,0.1,0.25,0.5,1.0]

A model is ``none`` or an ``a_max`` (m/s², the acceleration model). For each, the person ahead of the
robot, beside it and behind it; the method is ``wpg_gym.benchmark.freeze``'s. Prints a Markdown table.
"""

from __future__ import annotations

import argparse

from wpg_gym.benchmark.freeze import BEARINGS, crowd_fields, freeze_radius


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--models", default="none,0.05,0.1,0.25,0.5,1.0")
    a = ap.parse_args()
    print("| declared model | " + " | ".join(f"person {b}" for b in BEARINGS) + " |")
    print("|---|" + "---|" * len(BEARINGS))
    for model in a.models.split(","):
        radii = [freeze_radius(crowd_fields(model), b) for b in BEARINGS.values()]
        name = "none" if model == "none" else f"a_max = {float(model):g} m/s²"
        print(f"| {name} | " + " | ".join(f"{r:.2f} m" for r in radii) + " |", flush=True)


if __name__ == "__main__":
    main()
