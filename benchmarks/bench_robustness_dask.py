"""Robustness at scale on dask (issue 24, acceptance 3): N closed-loop drosophila hovers in Dryden turbulence on a
``distributed.LocalCluster``, and a subset of them flown again in this process, checked bit for bit.

``fwmav.analysis.robustness(..., executor=client.get_executor(), chunk_size=C)``: the batch of N flights (flight
``i`` in its own realization, seed ``i``) is cut into chunks of C vehicles, each one ``simulate`` call on a worker.
The subset is the flights ``[C - S/2, C + S/2)``, which straddle the first chunk boundary, flown as their own
batch in this process (``robustness(seed=C - S/2, flights=S)``): the largest distances and attitude errors must
equal the cluster's bit for bit.

Run:  python benchmarks/bench_robustness_dask.py [--flights 10000 --beats 100 --workers 2 --chunk 500]
      python benchmarks/bench_robustness_dask.py --smoke
Needs the ``distributed`` extra (``pip install "fwmav[distributed]"``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import machine

import fwmav as fw
from fwmav.analysis import robustness


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser()
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--flights", type=int, default=10_000)
    ap.add_argument("--beats", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunk", type=int, default=500)
    ap.add_argument("--subset", type=int, default=40)
    ap.add_argument("--intensity", type=float, default=0.25)
    ap.add_argument("--numba-threads", type=int, default=None,
                    help="NUMBA_NUM_THREADS of each worker (default: numba's, all cores)")
    args = ap.parse_args(argv)
    if args.smoke:
        args.flights, args.beats, args.chunk, args.subset = 6, 2, 3, 2
    if not 1 <= args.subset <= args.flights:
        raise SystemExit(f"--subset {args.subset}: must be between 1 and --flights ({args.flights})")
    print(machine())
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # an optional extra: skipped, as the benchmarks skip the engines they compare with
        print('skipped: this benchmark needs dask.distributed (pip install "fwmav[distributed]")')
        return {"skipped": True}
    fly = fw.presets.get_preset("drosophila")
    robustness(fly, args.intensity, flights=2, beats=1)  # warm: compiling or loading the loops is not the benchmark's
    env = {} if args.numba_threads is None else {"env": {"NUMBA_NUM_THREADS": str(args.numba_threads)}}
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      **env) as cl, Client(cl) as client:
        t0 = time.perf_counter()
        big = robustness(fly, args.intensity, flights=args.flights, beats=args.beats,
                         executor=client.get_executor(), chunk_size=args.chunk, progress=not args.smoke)
        wall = time.perf_counter() - t0
    k = min(max(args.chunk - args.subset // 2, 0), args.flights - args.subset)
    t1 = time.perf_counter()
    sub = robustness(fly, args.intensity, flights=args.subset, beats=args.beats, seed=k)
    sub_s = time.perf_counter() - t1
    same = bool(np.array_equal(sub.max_distance, big.max_distance[k:k + args.subset])
                and np.array_equal(sub.max_attitude_error, big.max_attitude_error[k:k + args.subset]))
    vb = args.flights * args.beats / wall
    print(f"{big.summary()}")
    print(f"dask LocalCluster, {args.workers} workers x 1 thread, chunks of {args.chunk}: {args.flights} flights x "
          f"{args.beats} wingbeats in {wall:.1f} s wall ({vb:.0f} vehicle-wingbeats/s, path {big.path})")
    print(f"subset: flights {k}..{k + args.subset - 1} (across the first chunk boundary) flown in this process in "
          f"{sub_s:.1f} s: {'bit-identical' if same else 'DIFFERENT'} to the cluster's")
    if not same:
        raise SystemExit("the cluster's flights differ from the one-process run")
    return {"wall_s": wall, "vehicle_beats_per_s": vb, "success_rate": big.success_rate, "bit_identical": same,
            "path": big.path}


if __name__ == "__main__":
    main()
