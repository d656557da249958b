"""Cost of checking every user callable's output (shape, finiteness, rotations) against a whole step.

Run:  python benchmarks/bench_checks.py          (3 runs, min and median)
      python benchmarks/bench_checks.py --smoke

For one vehicle, rkmk4, the checks a step runs are timed on their own (the kinematics check twice per step --
the wing motion is cached by t --, the aerodynamic-force check four times) and divided by the time of the
whole step in the same process. The target is <= 3 %.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from common import machine

import fwmav as fw
from fwmav._callables import _check_kinematics, _checked_array


def per_call(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def case(name: str, steps: int, calls: int) -> dict:
    pre = fw.presets.get_preset(name)
    kin = pre.kinematics
    s0 = pre.initial_state
    T = 1.0 / pre.frequency
    fw.simulate(pre.vehicle, s0, T / 10, T / steps, kinematics=kin, aero=pre.aero)  # warm-up
    t0 = time.perf_counter()
    fw.simulate(pre.vehicle, s0, T, T / steps, kinematics=kin, aero=pre.aero)
    step = (time.perf_counter() - t0) / steps
    out = kin(0.3 * T)
    check_kin = per_call(lambda: _check_kinematics(out, ()), calls)
    gf = np.zeros(12)
    check_aero = per_call(lambda: _checked_array("aero.generalized_force", gf, ((12,),), "a force"), calls) \
        if pre.aero is not None else 0.0
    checks = 2 * check_kin + 4 * check_aero
    return {"preset": name, "step_us": 1e6 * step, "checks_us": 1e6 * checks, "ratio": checks / step}


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--smoke", action="store_true")
    args = ap.parse_args(argv)
    print(machine())
    runs = 1 if args.smoke else 3
    steps, calls = (20, 200) if args.smoke else (400, 20000)
    rows = []
    for name in ("paper", "drosophila"):
        rs = [case(name, steps, calls) for _ in range(runs)]
        ratios = [r["ratio"] for r in rs]
        print(f"{name}: step {statistics.median([r['step_us'] for r in rs]):.0f} us, checks "
              f"{statistics.median([r['checks_us'] for r in rs]):.1f} us per step: {100 * min(ratios):.2f} % min, "
              f"{100 * statistics.median(ratios):.2f} % median")
        rows.append({"preset": name, "ratio_min": min(ratios), "ratio_median": statistics.median(ratios)})
    return rows


if __name__ == "__main__":
    main()
