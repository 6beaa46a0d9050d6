"""wpg-gym's cycle beside HuMoTo's C++ on the same machine, in alternated rounds (run on demand, never in the
test suite).

    python benchmarks/humoto_side.py --humoto PATH/TO/humoto_time [--rounds 15] [--reps 40]
    python benchmarks/humoto_side.py --humoto PATH/TO/humoto_time --walk obstacles [--rounds 7] [--reps 2]

``humoto_time`` is a small driver built against HuMoTo's wpg04 (its set-up and timed loop are those of
HuMoTo's own performance test): ``humoto_time --solver qpoases|qpoases_hot|qpmad --reps R`` runs HuMoTo's
default walk R times and prints the median time of a cycle (update, form, solve, state update) and the final
CoM. It is not part of wpg-gym: build HuMoTo (bip-team/humoto, with qpOASES 3.2.1 and qpmad) and the driver
as docs/speed.md says.

Each round runs, one after the other: HuMoTo with qpOASES (no hot start), with qpOASES hot-started (the last
solution and active set), with qpmad, and wpg-gym's default engine on the default walk replayed on one MPC
(its memos kept) and on walks never seen (a new ``com_velocity`` and ``theta_increment`` per walk, a new
MPC). Every side times the same number of cycles per round (``--reps`` walks of 74 cycles). A round's
figure is each side's median cycle; the table gives the median over rounds and, per round, wpg-gym's time
over HuMoTo's (the paired ratio: a slow stretch of the machine falls on the whole round). HuMoTo's final CoM
is checked against the reference walk's (``tests/data/humoto``) every round.

``--walk obstacles``: HuMoTo's two-circle obstacle test (498 cycles; its obstacle module,
bip-team/humoto-module-obstacle-avoidance, with ``humoto_time --walk obstacles``) beside wpg-gym's
``configs/obstacles_humoto.yaml``, the same walk in HuMoTo's semantics, on a new MPC per walk (HuMoTo's test
builds its objects anew too). HuMoTo's final CoM is checked against wpg-gym's to 1e-3 m (the solvers' walks
part by up to 7e-5 m).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench import _walk_times, new_walk  # noqa: E402  (this folder's bench.py, on sys.path as the script's)

from wpg_gym.config import from_dict, humoto_hrp2  # noqa: E402
from wpg_gym.mpc import WalkingMPC  # noqa: E402

HUMOTO = ("qpoases", "qpoases_hot", "qpmad")
_LINE = re.compile(r"median_us=([0-9.]+).*final_com=\(([-0-9.e]+),([-0-9.e]+)\)")


def humoto_round(binary: str, solver: str, reps: int, walk: str = "default") -> tuple[float, tuple[float, float]]:
    """(HuMoTo's median µs per cycle, its final CoM) from one run of the driver."""
    cmd = [binary, "--solver", solver, "--reps", str(reps)] + (["--walk", walk] if walk != "default" else [])
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{binary} --solver {solver} failed ({out.returncode}): {out.stderr.strip()[:300]}")
    m = _LINE.search(out.stdout)
    if m is None:
        raise SystemExit(f"{binary}: no 'median_us=... final_com=(x,y)' in its output: {out.stdout[:300]!r}")
    return float(m.group(1)), (float(m.group(2)), float(m.group(3)))


def _cycles(mpc: WalkingMPC) -> list[float]:
    """The seconds of each cycle of mpc's walk, from its start (bench.py's loop)."""
    return _walk_times(mpc, 1)[0]


def replayed(mpc: WalkingMPC, reps: int) -> float:
    return float(np.median(_walk_times(mpc, reps)[0])) * 1e6


def never_seen(rng: np.random.Generator, reps: int) -> float:
    times: list[float] = []
    for _ in range(reps):
        times += _cycles(WalkingMPC(from_dict({"walk": new_walk(rng)})))
    return float(np.median(times)) * 1e6


def obstacle_walks(reps: int) -> tuple[float, tuple[float, float]]:
    """wpg-gym's median µs per cycle on HuMoTo's obstacle test, a new MPC per walk, and its final CoM."""
    from wpg_gym.config import load_config

    times: list[float] = []
    for _ in range(reps):
        mpc = WalkingMPC(load_config(ROOT / "configs" / "obstacles_humoto.yaml"))
        times += _cycles(mpc)
    return float(np.median(times)) * 1e6, (float(mpc.com[0]), float(mpc.com[3]))


def main_obstacles(args: argparse.Namespace) -> None:
    obstacle_walks(1)  # kernels loaded
    rows: dict[str, list[float]] = {k: [] for k in (*HUMOTO, "obstacles")}
    for r in range(args.rounds):
        us, ours = obstacle_walks(args.reps)
        rows["obstacles"].append(us)
        for solver in HUMOTO:
            us, com = humoto_round(args.humoto, solver, args.reps, "obstacles")
            if max(abs(com[0] - ours[0]), abs(com[1] - ours[1])) > 1e-3:
                raise SystemExit(f"HuMoTo ({solver}) ended at CoM {com}, wpg-gym at {ours}: not the same walk")
            rows[solver].append(us)
        print(f"round {r + 1:2d}: " + " | ".join(f"{k} {v[-1]:6.1f}" for k, v in rows.items()), flush=True)
    print(f"\n{args.rounds} rounds, {args.reps} walks of 498 cycles per side and round; µs per cycle:")
    print("| | median of rounds | wpg-gym / it |")
    print("|---|---|---|")
    ours_t = np.array(rows["obstacles"])
    for k, v in rows.items():
        name = f"HuMoTo, {k}" if k in HUMOTO else "wpg-gym compiled, a new MPC per walk"
        print(f"| {name} | {statistics.median(v):.1f} | {np.median(ours_t / np.array(v)):.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--humoto", required=True, help="the humoto_time driver")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--reps", type=int, default=None, help="walks per side and round (default 40; 2 with obstacles)")
    ap.add_argument("--walk", choices=("default", "obstacles"), default="default")
    args = ap.parse_args()
    if args.reps is None:
        args.reps = 40 if args.walk == "default" else 2
    if args.rounds < 1 or args.reps < 1:
        raise SystemExit(f"--rounds and --reps must be at least 1 (got {args.rounds}, {args.reps})")
    if args.walk == "obstacles":
        return main_obstacles(args)
    ref = json.loads((ROOT / "tests/data/humoto/wpg04_default_final.json").read_text())
    ref_com = (float(ref["final_com"]["x"]), float(ref["final_com"]["y"]))
    mpc = WalkingMPC(humoto_hrp2())
    mpc.run()  # kernels loaded, memos filled: the replayed walk
    never_seen(np.random.default_rng(10**6), 2)
    rng = np.random.default_rng(0)
    rows: dict[str, list[float]] = {k: [] for k in (*HUMOTO, "replayed", "never seen")}
    for r in range(args.rounds):
        for solver in HUMOTO:
            us, com = humoto_round(args.humoto, solver, args.reps)
            if max(abs(com[0] - ref_com[0]), abs(com[1] - ref_com[1])) > 1e-6:
                raise SystemExit(f"HuMoTo ({solver}) ended at CoM {com}, not the reference walk's {ref_com}")
            rows[solver].append(us)
        rows["replayed"].append(replayed(mpc, args.reps))
        rows["never seen"].append(never_seen(rng, args.reps))
        print(f"round {r + 1:2d}: " + " | ".join(f"{k} {v[-1]:6.1f}" for k, v in rows.items()), flush=True)
    print(f"\n{args.rounds} rounds, {args.reps} walks of 74 cycles per side and round; µs per cycle:")
    print("| | median of rounds | wpg-gym replayed / it | wpg-gym never seen / it |")
    print("|---|---|---|---|")
    rep, new = np.array(rows["replayed"]), np.array(rows["never seen"])
    for k, v in rows.items():
        a = np.array(v)
        name = f"HuMoTo, {k}" if k in HUMOTO else f"wpg-gym compiled, {k}"
        print(f"| {name} | {statistics.median(v):.1f} | {np.median(rep / a):.2f} | {np.median(new / a):.2f} |")


if __name__ == "__main__":
    main()
