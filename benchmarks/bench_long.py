"""A long run keeps the rotations on SO(3) and its memory flat (saving only every save_every-th step).

Run:  python benchmarks/bench_long.py            (1e6 rkmk4 steps of the tumbling robot; several minutes)
      python benchmarks/bench_long.py --smoke    (1e3 steps)

Reports max |R^T R - I| over the torso and both wings at the end, and the process's peak resident memory
(``ru_maxrss``) after a run of n/100 steps and after one of n steps: with save_every = n the run keeps two
samples, so the peak must not grow with n (tracemalloc would measure the same, ten times slower).
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
from common import machine

import fwmav as fw
from fwmav.testing.problems import tumbling_robot


def run(n: int, dt: float = 1e-6) -> tuple[float, float, float]:
    veh, st0, torque = tumbling_robot()
    t0 = time.perf_counter()
    tr = fw.simulate(veh, st0, n * dt, dt, wing_torques=torque, save_every=n)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB -> MiB (Linux)
    R = np.concatenate([np.asarray(tr.states.R)[-1][None], np.asarray(tr.states.Q)[-1]])
    orth = float(np.max(np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3))))
    return orth, peak, wall


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--smoke", action="store_true")
    args = ap.parse_args(argv)
    print(machine())
    n = 1000 if args.smoke else 1_000_000
    o_small, m_small, w_small = run(n // 100)
    o, m, w = run(n)
    print(f"{n // 100} steps: max |R^T R - I| = {o_small:.2e}, peak RSS {m_small:.1f} MiB, {w_small:.1f} s")
    print(f"{n} steps: max |R^T R - I| = {o:.2e}, peak RSS {m:.1f} MiB, {w:.1f} s "
          f"({1e6 * w / n:.0f} us per step)")
    return {"steps": n, "orthogonality": o, "peak_MiB": m, "peak_MiB_small": m_small}


if __name__ == "__main__":
    main()
