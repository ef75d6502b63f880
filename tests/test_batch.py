"""`ct.plan_batch` (parallel in Rust, GIL released) and the `cobotraj batch` command."""

import csv
import subprocess
import sys
import threading

import numpy as np
import pytest

import cobotraj as ct

ROBOT = ct.Robot.paper_arm(60.0)


def circle(r, cx=330.0, cy=0.0, n=48):
    th = np.linspace(0.0, 2 * np.pi, n + 1)
    return np.column_stack([cx + r * np.cos(th), cy + r * np.sin(th), np.zeros_like(th)])


PATHS = [circle(20.0 + 4.0 * k, cx=300.0 + 5.0 * k) for k in range(10)] + [ct.reference_path()]
BAD = np.array([[300.0, 0.0, 0.0], [5000.0, 0.0, 0.0]])


def same(a, b):
    return a.duration == b.duration and np.array_equal(a.control_points, b.control_points) and np.array_equal(a.knots, b.knots)


@pytest.fixture(scope="module")
def serial():
    return [ct.plan(p, ROBOT, 200.0, 100.0) for p in PATHS]


@pytest.mark.parametrize("threads", [None, 1, 2, 3])
def test_order_kept_and_equal_to_serial_plan(serial, threads):
    out = ct.plan_batch(PATHS, ROBOT, 200.0, 100.0, threads=threads)
    assert len(out) == len(PATHS)
    assert all(isinstance(t, ct.Trajectory) and same(t, s) for t, s in zip(out, serial))


def test_options_are_passed_through():
    kw = dict(j_max=5000.0, l_step=5.0, joint_j_max=50.0, max_repair_rounds=2)
    b = ct.plan_batch(PATHS[:3], ROBOT, 150.0, 80.0, **kw)
    for p, t in zip(PATHS[:3], b):
        assert same(t, ct.plan(p, ROBOT, 150.0, 80.0, **kw))


def test_errors_return_puts_the_exception_in_its_slot(serial):
    paths = PATHS[:4] + [BAD] + PATHS[4:] + ["not a path"]
    out = ct.plan_batch(paths, ROBOT, 200.0, 100.0, errors="return")
    assert len(out) == len(paths)
    err = out[4]
    assert isinstance(err, ct.UnreachablePoint) and err.index == 1 and err.path_index == 4
    assert "5000" in str(err)
    assert isinstance(out[-1], ct.InvalidInput) and out[-1].path_index == len(paths) - 1
    good = out[:4] + out[5:-1]
    assert all(same(t, s) for t, s in zip(good, serial))


def test_errors_raise_raises_the_first_failure():
    with pytest.raises(ct.UnreachablePoint) as info:
        ct.plan_batch([PATHS[0], BAD, BAD[::-1]], ROBOT, 200.0, 100.0)
    assert info.value.path_index == 1


def test_bad_arguments():
    for kw in ({"threads": 0}, {"threads": 1.5}, {"threads": True}, {"errors": "ignore"}):
        with pytest.raises(ct.InvalidInput):
            ct.plan_batch(PATHS[:2], ROBOT, 200.0, 100.0, **kw)
    with pytest.raises(ct.InvalidInput):
        ct.plan_batch(PATHS[:2], ROBOT, -1.0, 100.0)
    with pytest.raises(ct.InvalidInput):
        ct.plan_batch(PATHS[:2], "robot", 200.0, 100.0)
    assert ct.plan_batch([], ROBOT, 200.0, 100.0) == []
    # a (B, N, 3) array is B paths
    stacked = np.stack([PATHS[0], PATHS[0] + [1.0, 0.0, 0.0]])
    assert len(ct.plan_batch(stacked, ROBOT, 200.0, 100.0)) == 2


def test_concurrent_calls_from_python_threads(serial):
    results = {}

    def work(k):
        results[k] = ct.plan_batch(PATHS, ROBOT, 200.0, 100.0, threads=2)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(results) == [0, 1, 2, 3]
    for out in results.values():
        assert all(same(t, s) for t, s in zip(out, serial))


def test_batch_trajectories_pickle(serial):
    import pickle

    t = ct.plan_batch(PATHS[:1], ROBOT, 200.0, 100.0)[0]
    assert same(pickle.loads(pickle.dumps(t)), serial[0])


def test_batch_command_with_one_bad_file(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    for k in range(3):
        np.savetxt(src / f"good{k}.csv", PATHS[k], delimiter=",", header="x,y,z", comments="")
    (src / "bad.csv").write_text("x,y,z\n300,0,0\n310,0,0\n320,oops,0\n")
    np.savetxt(src / "far.csv", BAD, delimiter=",")
    (src / "notes.txt").write_text("not a csv")
    out_dir = tmp_path / "out"
    out = subprocess.run(
        [sys.executable, "-m", "cobotraj", "batch", str(src), "--out", str(out_dir), "--threads", "2"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 1, out.stderr  # some failed
    assert "Traceback" not in out.stderr
    assert "3 of 5 planned, 2 failed" in out.stdout
    assert "bad.csv:4: malformed row" in out.stderr and "far.csv:2: point 1" in out.stderr
    with open(out_dir / "summary.csv") as fh:
        rows = {r["file"].rsplit("/", 1)[-1]: r for r in csv.DictReader(fh)}
    assert set(rows) == {"good0.csv", "good1.csv", "good2.csv", "bad.csv", "far.csv"}
    assert rows["bad.csv"]["status"] == "error" and ":4:" in rows["bad.csv"]["error"]
    assert rows["far.csv"]["status"] == "error" and "out of reach" in rows["far.csv"]["error"]
    for k in range(3):
        r = rows[f"good{k}.csv"]
        assert r["status"] == "ok"
        assert float(r["duration_s"]) == pytest.approx(ct.plan(PATHS[k], ROBOT, 200.0, 100.0).duration, rel=1e-6)
        folder = out_dir / f"good{k}"
        assert (folder / "trajectory.csv").exists() and (folder / "report.json").exists()
    assert not (out_dir / "bad").exists()
    # a glob that matches nothing is a usage error
    out = subprocess.run([sys.executable, "-m", "cobotraj", "batch", str(tmp_path / "*.nothing"), "--out", str(out_dir)],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert out.returncode == 2 and "no CSV files" in out.stderr
