"""Scale benchmarks (issue 15). Prints two tables; not a test.

1. **Scaling table.** ``SMILe.develop`` of one skill with a fixed small budget (5 babbling and
   20 acquisition episodes of at most 300 steps, start in the centre) on an open ``N x N`` grid
   (``Discrete(N*N)`` observations, 4 actions), for growing ``N``: states, states visited,
   primitive steps, develop time, the raw env loop (the same number of random primitive steps on
   the same env, same process) beside it and their ratio (times: best of 3), and the peak RSS of
   the process. The
   last line is the exponent ``b`` of ``time ~ states**b`` (least squares in log-log).
2. **Interest-solve table.** ``global_interest`` (Eq. 1 + Eq. 2) on the random-walk matrix of an
   open grid, per size and solver (``direct`` sparse LU, ``iterative`` Krylov + Eq. 2 sweeps):
   seconds, extra peak memory during the solve, and the max difference to the direct answer
   where both ran.

Each measurement runs in its own fresh Python process, so that peak RSS is its own.

Run: ``python benchmarks/bench_scale.py`` (add ``--quick`` for small sizes only, ``--only solve``
or ``--only scale`` for one table).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from typing import Any

SCALE_SIDES = (50, 100, 200, 400, 800)
SOLVE_SIDES = (10, 30, 45, 70, 100, 300, 1000, 3163)
DIRECT_MAX_SIDE = 1000  # the direct solve beyond this takes minutes and GiBs (issue 15)


# --- child processes ---------------------------------------------------------------------------
def _peak_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def _reset_peak() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # resets VmHWM to the current RSS (Linux >= 4.0)
        return True
    except OSError:
        return False


def _open_grid_env(side: int, max_steps: int) -> Any:
    import gymnasium as gym
    import numpy as np

    class OpenGrid(gym.Env[np.int64, np.int64]):
        """An open ``side x side`` grid; actions up, down, left, right (walls: stay)."""

        def __init__(self) -> None:
            self.side = side
            self.observation_space = gym.spaces.Discrete(side * side)
            self.action_space = gym.spaces.Discrete(4)
            self.pos = 0

        def reset(self, *, seed: int | None = None, options: Any = None) -> Any:
            super().reset(seed=seed)
            self.pos = (side // 2) * side + side // 2
            return np.int64(self.pos), {}

        def step(self, action: Any) -> Any:
            r, c = divmod(self.pos, side)
            a = int(action)
            if a == 0:
                r = max(r - 1, 0)
            elif a == 1:
                r = min(r + 1, side - 1)
            elif a == 2:
                c = max(c - 1, 0)
            else:
                c = min(c + 1, side - 1)
            self.pos = r * side + c
            return np.int64(self.pos), 0.0, False, False, {}

    return gym.wrappers.TimeLimit(OpenGrid(), max_episode_steps=max_steps)


def child_scale(side: int, repeats: int = 3) -> dict[str, Any]:
    import time

    import numpy as np

    from smile_sb3 import SMILe

    dev_times = []
    for _ in range(repeats):  # best of `repeats` (the same seed: the same run each time)
        env = _open_grid_env(side, 300)
        agent = SMILe(
            env,
            seed=0,
            babbling_episodes=5,
            babbling_episode_steps=300,
            acquisition_episodes=20,
            acquisition_episode_steps=300,
            min_prominence=0.0,
        )
        t = time.perf_counter()
        agent.develop(n_skills=1)
        dev_times.append(time.perf_counter() - t)
    dev_s = min(dev_times)
    peak = _peak_mib()
    rec = agent.records[0]
    steps = int(rec.steps["babbling_primitive"] + rec.steps["acquisition_primitive"])
    visited = len(rec.visited_states) if hasattr(rec, "visited_states") else None
    if visited is None:
        visited = int(np.count_nonzero(np.asarray(rec.babbling_counts)))
    raw_times = []
    for _ in range(repeats):
        raw = _open_grid_env(side, 300)
        raw.reset(seed=0)
        raw.action_space.seed(0)
        sample = raw.action_space.sample
        step = raw.step
        t = time.perf_counter()
        for _ in range(steps):
            _, _, term, trunc, _ = step(sample())
            if term or trunc:
                raw.reset()
        raw_times.append(time.perf_counter() - t)
    raw_s = min(raw_times)
    return {
        "states": side * side,
        "visited": visited,
        "steps": steps,
        "develop_s": dev_s,
        "raw_s": raw_s,
        "peak_mib": peak,
        "solver": getattr(rec, "interest_solver", "?"),
    }


def child_solve(side: int, method: str) -> dict[str, Any]:
    import time

    import numpy as np
    import scipy.sparse as sp

    from smile_sb3.interest import global_interest, smile_local_interest

    n = side * side
    idx = np.arange(n, dtype=np.int64).reshape(side, side)
    rows, cols = [], []
    ar = np.arange(side)
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        r = np.clip(ar + dr, 0, side - 1)
        c = np.clip(ar + dc, 0, side - 1)
        rows.append(idx.ravel())
        cols.append(idx[r][:, c].ravel())
    P = sp.csr_matrix(
        (np.full(4 * n, 0.25), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    del rows, cols, idx
    rho = smile_local_interest(P)
    base = _rss_mib()
    exact_peak = _reset_peak()
    t = time.perf_counter()
    x = global_interest(P, rho, 0.9, method=method)  # type: ignore[arg-type]
    sec = time.perf_counter() - t
    extra = _peak_mib() - base if exact_peak else float("nan")
    res = float(np.abs(rho + 0.9 * (P @ x) - x).max())
    np.save(f"/tmp/_bench_scale_{side}_{method}.npy", x)
    return {"states": n, "method": method, "seconds": sec, "extra_mib": extra, "residual": res}


# --- the parent --------------------------------------------------------------------------------
def _run_child(*args: str, timeout: float = 1800) -> dict[str, Any]:
    out = subprocess.run(
        [sys.executable, __file__, "--child", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"child {args} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _exponent(xs: list[float], ys: list[float]) -> float:
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx = sum(lx) / len(lx)
    my = sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def scale_table(sides: tuple[int, ...]) -> None:
    print("Scaling: SMILe.develop(n_skills=1) on an open N x N grid, fixed budget")
    print(
        f"{'N':>5} {'states':>9} {'visited':>8} {'steps':>7} {'develop s':>10} "
        f"{'raw loop s':>11} {'ratio':>7} {'peak RSS MiB':>13}"
    )
    rows = []
    for side in sides:
        r = _run_child("scale", str(side))
        rows.append(r)
        print(
            f"{side:>5} {r['states']:>9,} {r['visited']:>8,} {r['steps']:>7,} "
            f"{r['develop_s']:>10.3f} {r['raw_s']:>11.3f} {r['develop_s'] / r['raw_s']:>6.1f}x "
            f"{r['peak_mib']:>13.0f}",
            flush=True,
        )
    if len(rows) >= 2:
        b = _exponent([r["states"] for r in rows], [r["develop_s"] for r in rows])
        big = [r for r in rows if r["states"] >= 40_000]
        line = f"exponent of develop time in states: {b:.3f} (all sizes)"
        if len(big) >= 2:
            bb = _exponent([r["states"] for r in big], [r["develop_s"] for r in big])
            line += f", {bb:.3f} (>= 40k states, visited set fixed)"
        print(line)


def solve_table(sides: tuple[int, ...]) -> None:
    import numpy as np

    print("Interest solve: global_interest (Eq. 2, gamma 0.9) on an open-grid random walk")
    print(
        f"{'states':>11} {'solver':>10} {'seconds':>9} {'extra MiB':>10} "
        f"{'residual':>9} {'max |I - I_direct|':>19}"
    )
    for side in sides:
        methods = ["direct", "iterative"] if side <= DIRECT_MAX_SIDE else ["iterative"]
        res = {m: _run_child("solve", str(side), m) for m in methods}
        for m in methods:
            r = res[m]
            diff = ""
            if "direct" in res:
                a = np.load(f"/tmp/_bench_scale_{side}_{m}.npy")
                d = np.load(f"/tmp/_bench_scale_{side}_direct.npy")
                diff = f"{np.abs(a - d).max():.1e}"
            print(
                f"{r['states']:>11,} {m:>10} {r['seconds']:>9.3f} {r['extra_mib']:>10.1f} "
                f"{r['residual']:>9.1e} {diff:>19}",
                flush=True,
            )


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        kind = sys.argv[2]
        if kind == "scale":
            out = child_scale(int(sys.argv[3]))
        else:
            out = child_solve(int(sys.argv[3]), sys.argv[4])
        print(json.dumps(out))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--only", choices=("scale", "solve"), default=None)
    ap.add_argument("--sides", type=int, nargs="*", default=None, help="grid sides to run")
    args = ap.parse_args()
    if args.only in (None, "scale"):
        sides = tuple(args.sides or (SCALE_SIDES[:3] if args.quick else SCALE_SIDES))
        scale_table(sides)
    if args.only in (None, "solve"):
        if args.only is None:
            print()
        sides = tuple(args.sides or (SOLVE_SIDES[:6] if args.quick else SOLVE_SIDES))
        solve_table(sides)


if __name__ == "__main__":
    main()
