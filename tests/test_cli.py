"""The command line, end to end in a subprocess."""

import subprocess
import sys

import numpy as np


def run(*args):
    return subprocess.run([sys.executable, "-m", "cobotraj", *args], capture_output=True, text=True, timeout=120)


def test_cartesian_reference_path():
    out = run("cartesian")
    assert out.returncode == 0, out.stderr
    assert "duration" in out.stdout and "peak speed" in out.stdout


def test_cartesian_user_csv_and_bad_file(tmp_path):
    f = tmp_path / "p.csv"
    np.savetxt(f, [[0, 0, 0], [100, 0, 0], [100, 100, 0]], delimiter=",", header="x,y,z", comments="")
    out = run("cartesian", str(f))
    assert out.returncode == 0, out.stderr
    bad = run("cartesian", str(tmp_path / "missing.csv"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "error" in bad.stderr


def test_plan_reference_path_prints_the_report():
    out = run("plan")
    assert out.returncode == 0, out.stderr
    for word in ("execution time", "26.8", "66.8", "tool_acceleration", "deviation"):
        assert word in out.stdout
