"""The robustness figure and table of docs/wind.md: ``python docs/make_robustness_figure.py [FIGURE]``.

The drosophila hover under the per-wingbeat LQR of :func:`fwmav.analysis.hover_controller`, 200 flights of 100
wingbeats per turbulence intensity (seeds 10000-10199, L = 0.1 m, V = 1 m/s), on the compiled path if installed:
the success rate (within one body length) and the distribution of each flight's largest distance.
"""

import sys

import numpy as np

import fwmav as fw
from fwmav.analysis import robustness

INTENSITIES = (0.05, 0.1, 0.15, 0.25, 0.4)  # m/s


def main(path: str | None = None) -> list:
    fly = fw.presets.get_preset("drosophila")
    results = [robustness(fly, s, flights=200, beats=100, seed=10_000) for s in INTENSITIES]
    print("| sigma (m/s) | " + " | ".join(f"{s:.2f}" for s in INTENSITIES) + " |")
    print("| within one body length | " + " | ".join(f"{100 * r.success_rate:.1f} %" for r in results) + " |")
    med = [np.median(r.max_distance[np.isfinite(r.max_distance)] / r.body_length) for r in results]
    p90 = [np.percentile(r.max_distance[np.isfinite(r.max_distance)] / r.body_length, 90) for r in results]
    print("| largest distance, median (body lengths) | " + " | ".join(f"{m:.2f}" for m in med) + " |")
    print("| largest distance, 90 % (body lengths) | " + " | ".join(f"{m:.2f}" for m in p90) + " |")
    for r in results:
        print(r.summary())
    fw.plot.robustness(results, path or "docs/gallery/robustness_drosophila.png",
                       title="drosophila hover under the per-wingbeat LQR, Dryden turbulence L = 0.1 m, V = 1 m/s")
    return results


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
