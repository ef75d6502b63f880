"""`cobotraj.distributed.plan_many` on a LocalCluster of two worker processes: the same
trajectories as serial `ct.plan`, in the input order, failures in their slots."""

import pickle
import subprocess
import sys

import numpy as np
import pytest

import cobotraj as ct

distributed = pytest.importorskip("distributed")
from cobotraj.distributed import plan_many  # noqa: E402

ROBOT = ct.Robot.paper_arm(60.0)
V_MAX, A_MAX = 200.0, 100.0


def circle(r, cx, n):
    th = np.linspace(0.0, 2 * np.pi, n + 1)
    return np.column_stack([cx + r * np.cos(th), r * np.sin(th), np.zeros_like(th)])


# Different sizes and durations, so that a shuffled result cannot pass for the right one.
PATHS = [circle(15.0 + 3.0 * k, 290.0 + 4.0 * k, 20 + 7 * k) for k in range(9)] + [ct.reference_path()]
UNREACHABLE = np.array([[300.0, 0.0, 0.0], [5000.0, 0.0, 0.0]])


def same(a, b):
    return a.duration == b.duration and np.array_equal(a.control_points, b.control_points) and np.array_equal(a.knots, b.knots)


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            yield c


@pytest.fixture(scope="module")
def serial():
    return [ct.plan(p, ROBOT, V_MAX, A_MAX) for p in PATHS]


@pytest.mark.parametrize("chunk", [None, 1, 3, 100])
def test_equal_to_serial_plan_in_input_order(client, serial, chunk):
    out = plan_many(PATHS, ROBOT, client, V_MAX, A_MAX, chunk=chunk)
    assert len(out) == len(PATHS)
    assert all(isinstance(t, ct.Trajectory) and same(t, s) for t, s in zip(out, serial))
    assert all(t.verify()["ok"] for t in out)


def test_chunks_are_spread_over_both_workers(client):
    with distributed.get_task_stream(client) as stream:
        plan_many(PATHS, ROBOT, client, V_MAX, A_MAX, chunk=1)
    tasks = [t for t in stream.data if t["key"].startswith("_plan_chunk")]
    assert len(tasks) == len(PATHS)
    assert len({t["worker"] for t in tasks}) == 2


def test_plan_options_pass_through(client):
    kw = dict(j_max=5000.0, l_step=5.0, joint_j_max=50.0, max_repair_rounds=2)
    out = plan_many(PATHS[:4], ROBOT, client, 150.0, 80.0, chunk=2, **kw)
    for p, t in zip(PATHS[:4], out):
        assert same(t, ct.plan(p, ROBOT, 150.0, 80.0, **kw))


def test_errors_return_keeps_failures_in_their_slots(client, serial):
    paths = PATHS[:3] + [UNREACHABLE] + PATHS[3:6] + ["not a path"] + PATHS[6:]
    out = plan_many(paths, ROBOT, client, V_MAX, A_MAX, chunk=3, errors="return")
    assert len(out) == len(paths)
    far, bad = out[3], out[7]
    # path_index counts in the whole collection, not in the chunk the worker saw.
    assert isinstance(far, ct.UnreachablePoint) and far.path_index == 3 and far.index == 1 and "5000" in str(far)
    assert isinstance(bad, ct.InvalidInput) and bad.path_index == 7 and "paths[7]" in str(bad)
    good = [r for k, r in enumerate(out) if k not in (3, 7)]
    assert all(same(t, s) for t, s in zip(good, serial))


def test_errors_raise_raises_the_first_failure(client):
    paths = PATHS[:5] + [UNREACHABLE] + PATHS[5:] + [UNREACHABLE[::-1]]
    with pytest.raises(ct.UnreachablePoint) as info:
        plan_many(paths, ROBOT, client, V_MAX, A_MAX, chunk=2)
    assert info.value.path_index == 5


def test_bad_limit_fails_every_path_in_its_slot(client):
    out = plan_many(PATHS[:3], ROBOT, client, -1.0, A_MAX, chunk=2, errors="return")
    assert [type(e) for e in out] == [ct.InvalidInput] * 3
    assert [e.path_index for e in out] == [0, 1, 2] and all("v_max" in str(e) for e in out)


def test_bad_arguments_fail_before_submitting(client):
    for kw in ({"chunk": 0}, {"chunk": 2.5}, {"chunk": True}, {"errors": "ignore"}, {"threads": 0}):
        with pytest.raises(ct.InvalidInput):
            plan_many(PATHS[:2], ROBOT, client, V_MAX, A_MAX, **kw)
    with pytest.raises(ct.InvalidInput, match="robot"):
        plan_many(PATHS[:2], "paper", client, V_MAX, A_MAX)
    with pytest.raises(ct.InvalidInput, match="paths"):
        plan_many(42, ROBOT, client, V_MAX, A_MAX)
    assert plan_many([], ROBOT, client, V_MAX, A_MAX) == []


def test_trajectory_pickle_is_compact(serial):
    """What travels back from a worker: knots, control points, planned and corridor points and speeds, the
    limits and the report; nothing sampled."""
    t = serial[-1]
    blob = pickle.dumps(t)
    parts = t.knots.nbytes + t.control_points.nbytes + t.planned_points.nbytes + t.corridor_points.nbytes + t.lookahead_speeds.nbytes
    assert len(blob) < 1.25 * parts
    assert len(pickle.dumps(ROBOT)) < 200


def test_import_cobotraj_does_not_import_dask():
    code = "import sys, cobotraj, cobotraj.distributed; print('dask' in sys.modules, 'distributed' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["False", "False"]
