"""The core has no global state: `plan` and `plan_batch` called from several Python threads at
once give bitwise the serial results, errors raised in threads stay in their threads, and
planning many paths (failures included) keeps the process's memory flat.

COBOTRAJ_LEAK_PLANS sets how many plans the memory test makes (default 2000; the long run of
10,000 is `COBOTRAJ_LEAK_PLANS=10000 pytest tests/test_concurrency.py -s`)."""

from __future__ import annotations

import gc
import os
import pickle
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import cobotraj as ct

ROBOT = ct.Robot.paper_arm(60.0)
V_MAX, A_MAX = 200.0, 100.0
THREADS = 4


def circle(r, cx, n):
    th = np.linspace(0.0, 2 * np.pi, n + 1)
    return np.column_stack([cx + r * np.cos(th), r * np.sin(th), np.zeros_like(th)])


PATHS = [circle(12.0 + 4.0 * k, 280.0 + 6.0 * k, 16 + 9 * k) for k in range(12)] + [ct.reference_path()]
UNREACHABLE = np.array([[300.0, 0.0, 0.0], [310.0, 0.0, 0.0], [5000.0, 0.0, 0.0]])
NAN_POINT = np.array([[300.0, 0.0, 0.0], [np.nan, 0.0, 0.0], [320.0, 0.0, 0.0]])
# (path, the error it must raise, the index of the point it must name)
BAD = [(UNREACHABLE, ct.UnreachablePoint, 2), (NAN_POINT, ct.InvalidInput, 1), ([["a", "b", "c"]] * 2, ct.InvalidInput, None)]


def same(a, b):
    return a.duration == b.duration and np.array_equal(a.knots, b.knots) and np.array_equal(a.control_points, b.control_points)


@pytest.fixture(scope="module")
def serial():
    return [ct.plan(p, ROBOT, V_MAX, A_MAX) for p in PATHS]


def test_plan_from_threads_is_bitwise_serial(serial):
    # Each path three times in a shuffled order, so that the threads plan different paths at once.
    order = np.random.default_rng(1).permutation(np.repeat(np.arange(len(PATHS)), 3))
    with ThreadPoolExecutor(THREADS) as pool:
        out = list(pool.map(lambda k: ct.plan(PATHS[k], ROBOT, V_MAX, A_MAX), order))
    assert all(same(t, serial[k]) for k, t in zip(order, out))


def test_plan_batch_from_threads_is_bitwise_serial(serial):
    paths = PATHS[:6] + [UNREACHABLE] + PATHS[6:]

    def work(threads):
        return ct.plan_batch(paths, ROBOT, V_MAX, A_MAX, threads=threads, errors="return")

    with ThreadPoolExecutor(THREADS) as pool:
        results = list(pool.map(work, [1, 2, None, 2, 1, None, 2, 1]))
    for out in results:
        assert isinstance(out[6], ct.UnreachablePoint) and out[6].path_index == 6
        assert all(same(t, s) for t, s in zip(out[:6] + out[7:], serial))


def test_errors_in_threads_stay_in_their_threads(serial):
    jobs = [("good", k) for k in range(len(PATHS))] + [("bad", k) for k in range(len(BAD))] * 4
    order = np.random.default_rng(2).permutation(len(jobs))

    def work(job):
        kind, k = job
        if kind == "good":
            return ct.plan(PATHS[k], ROBOT, V_MAX, A_MAX)
        try:
            ct.plan(BAD[k][0], ROBOT, V_MAX, A_MAX)
        except ct.PlanningError as exc:
            return exc
        return None

    with ThreadPoolExecutor(THREADS) as pool:
        out = list(pool.map(work, [jobs[i] for i in order]))
    for i, r in zip(order, out):
        kind, k = jobs[i]
        if kind == "good":
            assert same(r, serial[k])
        else:
            _, cls, index = BAD[k]
            assert type(r) is cls and r.index == index and str(r)


def resident_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def short_paths(n: int, seed: int) -> list[np.ndarray]:
    """Random reachable closed loops of 5-30 points in front of the arm."""
    rng = np.random.default_rng(seed)
    return [circle(rng.uniform(5.0, 60.0), rng.uniform(300.0, 360.0), int(rng.integers(5, 31))) for _ in range(n)]


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="reads the resident set size from /proc")
def test_memory_stays_flat_over_many_plans():
    """Every tenth plan fails (out of reach or NaN), every fifth trajectory is evaluated, every
    fifth is pickled and its copy reports (certifying itself on that first use), and batches
    of plan_batch (one failure each) are mixed in; after a warm-up the resident set must stay
    within 2 MiB (the allocator's noise is about ±1 MiB, whatever n). A leaked
    trajectory of these paths holds at least its knots, control points and planned points
    (about 8 kB), so leaking one in four plans would already grow it by 2n kB."""
    n = int(os.environ.get("COBOTRAJ_LEAK_PLANS", "2000"))
    paths = short_paths(200, seed=3)
    t = np.linspace(0.0, 1.0, 500)

    def plan_some(k: int, count: int) -> int:
        """Plan `count` paths from the k-th kind of call on; the next k."""
        done = 0
        while done < count:
            p = paths[k % len(paths)]
            if k % 10 == 9:
                bad = p.copy()
                bad[len(bad) // 2] = (5000.0, 0.0, 0.0) if k % 20 == 9 else (np.nan, 0.0, 0.0)
                with pytest.raises(ct.PlanningError):
                    ct.plan(bad, ROBOT, V_MAX, A_MAX)
                done += 1
            elif k % 25 == 0:
                batch = [paths[(k + j) % len(paths)] for j in range(8)] + [UNREACHABLE]
                out = ct.plan_batch(batch, ROBOT, V_MAX, A_MAX, threads=2, errors="return")
                assert isinstance(out[-1], ct.UnreachablePoint)
                done += len(batch)
            else:
                traj = ct.plan(p, ROBOT, V_MAX, A_MAX)
                if k % 5 == 0:
                    traj.q(t * traj.duration), traj.tool_velocity(t), traj.report()
                elif k % 5 == 1:  # unpickled: certified on its first report
                    pickle.loads(pickle.dumps(traj)).report()
                done += 1
            k += 1
        return k

    warm = 300
    k = plan_some(0, warm)
    gc.collect()
    before = resident_bytes()
    plan_some(k, n)
    gc.collect()
    after = resident_bytes()
    print(f"\n{n} plans after {warm} warm-up: RSS {before / 2**20:.2f} MiB -> {after / 2**20:.2f} MiB ({(after - before) / 2**10:+.0f} KiB)")
    assert after - before < 2 * 2**20
