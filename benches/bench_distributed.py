"""Benchmark of ``cobotraj.distributed.plan_many`` on a local Dask cluster against a serial
``plan_batch(threads=1)`` of the same paths, measured in the same run, and of what one
trajectory costs to unpickle (the certificate is computed on first use, not on loading)
against planning it.

    python benches/bench_distributed.py [--paths 100] [--workers 2] [--repeat 5]

Needs the ``dask`` extra (``pip install 'cobotraj[dask]'``). Units: mm, rad, s.
"""

from __future__ import annotations

import argparse
import pickle
import statistics

import numpy as np

import cobotraj as ct
import cobotraj.distributed as ctd
from stats import describe, timeit


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--paths", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    robot = ct.Robot.paper_arm()
    ref = ct.reference_path()
    rng = np.random.default_rng(3)
    # Reference-size paths: the reference path shifted by up to 15 mm in the table plane, away
    # from the base (towards it, the elbow leaves its range).
    paths = [ref + [rng.uniform(0.0, 15.0), rng.uniform(-15.0, 15.0), 0.0] for _ in range(args.paths)]
    limits = {"v_max": 200.0, "a_max": 100.0}

    one = ct.plan(ref, robot, **limits)
    blob = pickle.dumps(one)
    plan_one = timeit(lambda: ct.plan(ref, robot, **limits), args.repeat * 10)
    load_one = timeit(lambda: pickle.loads(blob), args.repeat * 10)
    load_report = timeit(lambda: pickle.loads(blob).report(), args.repeat * 10)

    serial = timeit(lambda: ct.plan_batch(paths, robot, threads=1, **limits), args.repeat)
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
        dist = timeit(lambda: ctd.plan_many(paths, robot, client, **limits), args.repeat)
        got = ctd.plan_many(paths, robot, client, **limits)
    same = all(np.array_equal(a.control_points, b.control_points) for a, b in zip(got, ct.plan_batch(paths, robot, **limits)))

    print(f"one reference path ({len(blob)} bytes pickled):")
    print(f"  ct.plan                       {describe(plan_one, unit='ms')}")
    print(f"  pickle.loads                  {describe(load_one, unit='ms')}")
    print(f"  pickle.loads + report()       {describe(load_report, unit='ms')}")
    print(f"  plan / loads = {statistics.median(plan_one) / statistics.median(load_one):.0f}")
    print(f"{args.paths} reference-size paths:")
    print(f"  plan_batch(threads=1)         {describe(serial, unit='s')}")
    print(f"  plan_many, {args.workers} local workers   {describe(dist, unit='s')}")
    print(f"  serial / plan_many = {statistics.median(serial) / statistics.median(dist):.2f}   (results identical: {same})")


if __name__ == "__main__":
    main()
