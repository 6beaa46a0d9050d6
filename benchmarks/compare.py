"""Two checkouts in one process, measured in alternated blocks: paired ratios that shared-machine noise
does not swamp (run on demand, never in the test suite).

    python benchmarks/compare.py OTHER_CHECKOUT              # env, walks never seen, default walk warm
    python benchmarks/compare.py OTHER_CHECKOUT --what env --blocks 60

This checkout's ``wpg_gym`` is compared with OTHER_CHECKOUT's, which is copied to a cache folder as the
package ``wpg_gym_other`` (its environment ids become ``wpg_gym_other/...``; its numba kernels compile
once there, about a minute). Blocks of the same work alternate between the two (ABBA order), so a slow
spell of the machine falls on both; each block's time of the new code over the old is a paired ratio,
and its median and quartiles are printed. On the 2-core shared machines of this project, runs of one
checkout in separate processes differ by up to 1.9x, while the paired ratio's quartiles span a few percent.

- env: SafeWalk1 with the MPC filter, seeded random actions, blocks of 40 env steps;
- crowd: SafeWalk4 with 30 people (density 0.3), the same, blocks of 10 env steps;
- cold: a walk never seen (new com_velocity and theta_increment, a new MPC), the median cycle of the walk;
- warm: HuMoTo's default walk repeated on one MPC, the median cycle.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import shutil
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(HERE))

_LITERAL = re.compile(r"""(["'])wpg_gym([./])""")


def _twin(other: Path) -> Path:
    """A copy of other/wpg_gym importable as wpg_gym_other (cached by the source's content)."""
    src = other / "wpg_gym"
    if not (src / "__init__.py").exists():
        raise SystemExit(f"{other}: no wpg_gym package there")
    files = sorted(p for p in src.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    digest = hashlib.sha1()
    for p in files:
        digest.update(str(p.relative_to(src)).encode())
        digest.update(p.read_bytes())
    root = Path.home() / ".cache" / "wpg_gym" / "compare" / digest.hexdigest()[:16]
    dst = root / "wpg_gym_other"
    if not dst.exists():
        tmp = root / "tmp"
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(src, tmp, ignore=shutil.ignore_patterns("__pycache__"))
        for p in tmp.rglob("*.py"):  # the package's own names in string literals: entry points, env ids
            text = p.read_text()
            new = _LITERAL.sub(r"\1wpg_gym_other\2", text)
            if new != text:
                p.write_text(new)
        tmp.rename(dst)
    return root


def _env_block(env_id: str, warmup: int = 150, steps: int = 40, **kwargs):
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)

    def run(n: int) -> float:
        t0 = time.perf_counter()
        for _ in range(n):
            *_, term, trunc, _ = env.step(env.action_space.sample())
            if term or trunc:
                env.reset()
        return (time.perf_counter() - t0) / n

    run(warmup)  # kernels loaded, caches as in a run
    return lambda: run(steps)


def _walk_blocks(pkg, kind: str):
    mpc_mod = __import__(f"{pkg}.mpc", fromlist=["WalkingMPC"])
    cfg_mod = __import__(f"{pkg}.config", fromlist=["from_dict"])
    warm = mpc_mod.WalkingMPC(cfg_mod.humoto_hrp2())
    warm.run()
    seeds = iter(range(10**9))

    def cycles(mpc) -> float:
        ts = []
        while True:
            t0 = time.perf_counter()
            rec = mpc.step()
            ts.append(time.perf_counter() - t0)
            if rec is None:
                return float(np.median(ts))

    def block() -> float:
        if kind == "warm":
            warm.reset()
            return cycles(warm)
        rng = np.random.default_rng(next(seeds))
        walk = {
            "com_velocity": [float(rng.uniform(0.05, 0.2)), float(rng.uniform(-0.05, 0.05))],
            "theta_increment": float(rng.uniform(-0.1, 0.1)),
        }
        return cycles(mpc_mod.WalkingMPC(cfg_mod.from_dict({"walk": walk})))

    return block


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("other", type=Path, help="the checkout to compare with (the old code)")
    ap.add_argument("--what", choices=("env", "crowd", "cold", "warm", "all"), default="all")
    ap.add_argument("--blocks", type=int, default=40, help="blocks per checkout (default 40)")
    args = ap.parse_args()
    sys.path.insert(0, str(_twin(args.other.resolve())))
    import wpg_gym_other  # noqa: F401

    import wpg_gym  # noqa: F401

    kinds = ("env", "cold", "warm") if args.what == "all" else (args.what,)
    for kind in kinds:
        if kind == "env":
            blocks = {"old": _env_block("wpg_gym_other/SafeWalk1-v0"), "new": _env_block("wpg_gym/SafeWalk1-v0")}
        elif kind == "crowd":  # SafeWalk4 with 30 people (0.3 per m² of its 10 x 10 m room)
            blocks = {
                name: _env_block(f"{pkg}/SafeWalk4-v0", 20, 10, crowd={"density": 0.3})
                for name, pkg in (("old", "wpg_gym_other"), ("new", "wpg_gym"))
            }
        else:
            blocks = {"old": _walk_blocks("wpg_gym_other", kind), "new": _walk_blocks("wpg_gym", kind)}
        times: dict[str, list[float]] = {"old": [], "new": []}
        for b in range(args.blocks):  # block b of each checkout: the same work (cold: the same walk, seed b)
            for name in ("old", "new") if b % 2 == 0 else ("new", "old"):
                times[name].append(blocks[name]())
        old, new = np.array(times["old"]), np.array(times["new"])
        r = new / old
        if kind in ("env", "crowd"):
            figs = f"old {np.median(1 / old):.0f} steps/s, new {np.median(1 / new):.0f} steps/s"
        else:
            figs = f"old {np.median(old) * 1e6:.1f} us, new {np.median(new) * 1e6:.1f} us per cycle"
        print(
            f"{kind:5s}: {figs} (medians of blocks); new/old time per block: median {np.median(r):.3f}, "
            f"quartiles {np.percentile(r, 25):.3f}-{np.percentile(r, 75):.3f} ({args.blocks} blocks each)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
