"""`cobotraj plan` end to end in a subprocess: the reference path, a user CSV, every bad input
(exit code 2, one line naming the line or index, no traceback), the files of --out checked
against the API, a robot from a TOML file, and the plots."""

import json
import subprocess
import sys

import numpy as np
import pytest

import cobotraj as ct
from cobotraj.cli import read_points, trajectory_columns

HAVE_MPL = True
try:
    import matplotlib  # noqa: F401
except ImportError:  # pragma: no cover - CI installs it with the test extra
    HAVE_MPL = False

PNGS = ["fig6_path.png", "fig7_speed.png", "fig8_joints.png", "fig10_tool.png", "fig11_time_above.png"]


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cobotraj", *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def user_path():
    """A closed rounded square on the paper arm's table, mm (the test's own path)."""
    pts = []
    for k, (cx, cy) in enumerate([(360.0, -40.0), (360.0, 40.0), (280.0, 40.0), (280.0, -40.0)]):
        a0 = -np.pi / 2 + k * np.pi / 2
        for a in np.linspace(a0, a0 + np.pi / 2, 8, endpoint=False):
            pts.append([cx + 20 * np.cos(a), cy + 20 * np.sin(a), 0.0])
    pts.append(pts[0])
    return np.array(pts)


def test_default_path_prints_the_table_beside_the_papers_figures():
    out = run("plan")
    assert out.returncode == 0, out.stderr
    s = out.stdout
    for word in ("reference path, 686 points", "execution time", "26.8", "66.8", "> 20", "> 15", "~75%", "tool_acceleration", "deviation"):
        assert word in s, word
    ours = float(next(line for line in s.splitlines() if "execution time" in line).split()[-2])
    assert ours == pytest.approx(ct.plan(ct.reference_path(), ct.Robot.paper_arm(60.0), 200.0, 100.0).duration, abs=1e-3)


def test_json_is_the_report():
    out = run("plan", "--json", "--v-max", "150")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    traj = ct.plan(ct.reference_path(), ct.Robot.paper_arm(60.0), 150.0, 100.0)
    assert doc["report"]["duration_s"] == pytest.approx(traj.duration, rel=1e-12)
    assert doc["limits"]["v_max_mm_s"] == 150.0 and doc["verify_ok"] is True
    # The paper's figures are for its limits (v_max 200 mm/s): no paper column at 150 mm/s.
    assert "paper" not in doc
    assert max(doc["report"]["limit_ratios"].values()) <= 1.0 + 1e-9
    doc = json.loads(run("plan", "--json").stdout)
    assert doc["paper"]["duration_s"] == 26.8


def test_paper_column_only_for_the_reference_path_on_the_paper_arm(tmp_path):
    f = tmp_path / "square.csv"
    f.write_text("\n".join(",".join(f"{v:.17g}" for v in p) for p in user_path()) + "\n")
    for args in ((str(f),), ("--tool-length", "80"), ("--a-max", "120"), ("--j-max", "2000")):
        out = run("plan", *args)
        assert out.returncode == 0, out.stderr
        header = next(line for line in out.stdout.splitlines() if "figure" in line)
        assert "paper" not in header and "26.8" not in out.stdout and "~75%" not in out.stdout, (args, out.stdout)


def test_user_csv_out_files_match_the_api(tmp_path):
    pts = user_path()
    f = tmp_path / "square.csv"
    # whitespace separated, x_mm header, a comment and a blank line
    f.write_text("# my path\nx_mm y_mm z_mm\n\n" + "\n".join(" ".join(f"{v:.17g}" for v in p) for p in pts) + "\n")
    out_dir = tmp_path / "out"
    out = run("plan", str(f), "--out", str(out_dir), "--rate", "500", "--a-max", "80")
    assert out.returncode == 0, out.stderr
    assert f"{len(pts)} points" in out.stdout

    traj = ct.plan(pts, ct.Robot.paper_arm(60.0), 200.0, 80.0)
    with open(out_dir / "trajectory.csv") as fh:
        header = fh.readline().strip().split(",")
    assert header == trajectory_columns(4)
    data = np.loadtxt(out_dir / "trajectory.csv", delimiter=",", skiprows=1)
    s = traj.sample(500.0)
    assert data.shape == (len(s.t), len(header))
    t = data[:, 0]
    np.testing.assert_allclose(t, s.t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(data[:, 1:5], traj.q(t), rtol=1e-10, atol=1e-11)
    np.testing.assert_allclose(data[:, 5:9], traj.qd(t), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(data[:, 17:20], traj.tool_position(t), rtol=1e-10, atol=1e-9)
    # The CSV's times carry 12 digits (~1e-11 s here): the speed at the rounded time differs by up
    # to a_max * 1e-11 mm/s.
    np.testing.assert_allclose(data[:, 20], np.linalg.norm(traj.tool_velocity(t), axis=1), rtol=1e-9, atol=1e-7)
    assert data[:, 21].max() <= 80.0 * (1 + 1e-6)  # tool acceleration, certified

    doc = json.loads((out_dir / "report.json").read_text())
    assert doc["report"]["duration_s"] == pytest.approx(traj.duration, rel=1e-12)
    assert doc["input"]["points"] == len(pts)
    if HAVE_MPL:
        for png in PNGS:
            assert (out_dir / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png


BAD = {
    "missing": (None, "no such file"),
    "malformed": ("x,y,z\n300,0,0\n310,0,0\n320,zero,0\n", ":4: malformed row"),
    "short_row": ("300,0,0\n310,0\n", ":2: malformed row"),
    "nan": ("300 0 0\n310 0 0\n320 nan 0\n", ":3: y = nan"),
    "inf": ("300,0,0\n310,0,inf\n", ":2: z = inf"),
    "one_point": ("x,y,z\n300,0,0\n", "1 point; a path needs at least 2"),
    "empty": ("x,y,z\n", "0 points"),
    "bad_header": ("a,b,c\n1,2,3\n", ":1: neither a header"),
    "unreachable": ("x,y,z\n300,0,0\n310,0,0\n5000,20,0\n", ":4: point 2 (5000.000000, 20.000000, 0.000000) mm is out of reach"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, case):
    text, needle = BAD[case]
    f = tmp_path / f"{case}.csv"
    if text is not None:
        f.write_text(text)
    out = run("plan", str(f))
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cobotraj: error: "), out.stderr
    assert needle in lines[0], lines[0]
    assert str(f) in lines[0]


def test_bad_arguments_are_exit_code_2(tmp_path):
    for args in (["--rate", "0"], ["--v-max", "-1"], ["--robot", str(tmp_path / "none.toml")]):
        out = run("plan", *args)
        assert out.returncode == 2 and "Traceback" not in out.stderr and "error" in out.stderr, (args, out.stderr)


def test_read_points_formats(tmp_path):
    pts = user_path()[:5].tolist()
    variants = {
        "plain_comma": "\n".join(",".join(map(repr, p)) for p in pts),
        "plain_space": "\n".join("  ".join(map(repr, p)) for p in pts),
        "header_xyz": "x, y, z\n" + "\n".join(", ".join(map(repr, p)) for p in pts),
        "header_extra_cols": "id,Z,x,Y\n" + "\n".join(f"{k},{p[2]!r},{p[0]!r},{p[1]!r}" for k, p in enumerate(pts)),
        "header_mm_crlf": "x_mm,y_mm,z_mm\r\n" + "\r\n".join(",".join(map(repr, p)) for p in pts),
    }
    for name, text in variants.items():
        f = tmp_path / f"{name}.csv"
        f.write_text(text + "\n")
        got, lines = read_points(str(f))
        np.testing.assert_array_equal(got, pts, err_msg=name)
        assert len(lines) == len(pts)


UR5_TOML = """
# UR5, standard D-H: d (mm), a (mm), alpha (rad), offset (rad) per joint
name = "UR5"
convention = "standard"
dh = [
  [89.159,  0.0,     1.5707963267948966, 0.0],
  [0.0,    -425.0,   0.0,                0.0],
  [0.0,    -392.25,  0.0,                0.0],
  [109.15,  0.0,     1.5707963267948966, 0.0],
  [94.65,   0.0,    -1.5707963267948966, 0.0],
  [82.3,    0.0,     0.0,                0.0],
]
joint_ranges = [[-6.283, 6.283], [-6.283, 6.283], [-3.1416, 3.1416], [-6.283, 6.283], [-6.283, 6.283], [-6.283, 6.283]]
v_max = 3.14
a_max = [5.0, 5.0, 5.0, 8.0, 8.0, 8.0]
"""


def test_robot_from_toml(tmp_path):
    robot = tmp_path / "ur5.toml"
    robot.write_text(UR5_TOML)
    # From the robot's joints (tool down), as a 6-joint arm holds its orientation there.
    q_start = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
    th = np.linspace(0.0, 2 * np.pi, 41)
    pts = ct.Robot.from_toml(robot).fk(np.array(q_start)) + np.column_stack([50 * np.cos(th) - 50, 50 * np.sin(th), 0 * th])
    f = tmp_path / "circle.csv"
    np.savetxt(f, pts, delimiter=",", header="x,y,z", comments="")
    out = run("plan", str(f), "--robot", str(robot), "--json", "--q-start", ",".join(map(str, q_start)))
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["input"]["robot"].startswith("UR5 (6 joints") and doc["verify_ok"]
    bad = tmp_path / "bad.toml"
    bad.write_text(UR5_TOML.replace("v_max = 3.14", ""))
    out = run("plan", str(f), "--robot", str(bad))
    assert out.returncode == 2 and "missing key 'v_max'" in out.stderr and "Traceback" not in out.stderr
    bad.write_text(UR5_TOML.replace("v_max = 3.14", "v_max = [1, 2]"))
    out = run("plan", str(f), "--robot", str(bad))
    assert out.returncode == 2 and "v_max" in out.stderr and "Traceback" not in out.stderr
    bad.write_text("dh = [[1, 2")
    out = run("plan", str(f), "--robot", str(bad))
    assert out.returncode == 2 and "not valid TOML" in out.stderr


def test_without_matplotlib_csv_and_json_are_still_written(tmp_path):
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "from cobotraj.cli import main\n"
        f"sys.exit(main(['plan', '--out', {str(tmp_path)!r}, '--rate', '100']))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "pip install 'cobotraj[plot]'" in out.stderr
    assert (tmp_path / "trajectory.csv").exists() and (tmp_path / "report.json").exists()
    assert not any((tmp_path / png).exists() for png in PNGS)


@pytest.mark.skipif(not HAVE_MPL, reason="matplotlib not installed (the plot extra)")
def test_figures_are_matplotlib_figures():
    from matplotlib.figure import Figure

    from cobotraj import plots

    traj = ct.plan(user_path(), ct.Robot.paper_arm(60.0), 200.0, 100.0)
    for name in ("figure_path", "figure_speed", "figure_joints", "figure_tool", "figure_time_above"):
        fig = getattr(plots, name)(traj)
        assert isinstance(fig, Figure) and fig.axes, name
        plots.close(fig)
    rep = traj.report()
    above = plots.time_above(traj, [0.5, 0.8])
    np.testing.assert_allclose(above, [rep["time_above_0.5_a_max_s"], rep["time_above_0.8_a_max_s"]], atol=2e-3)
