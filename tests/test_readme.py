"""The README's Python runs as written (the URDF block with the test's UR5e beside it)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from urdf_robots import UR5E_LIMITS_YAML, ur5e_urdf

README = Path(__file__).resolve().parents[1] / "README.md"


def blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)


def test_the_urdf_block_plans_from_the_joints(tmp_path, monkeypatch):
    pytest.importorskip("yaml")
    (tmp_path / "ur5e.urdf").write_text(ur5e_urdf())
    (tmp_path / "joint_limits.yaml").write_text(UR5E_LIMITS_YAML)
    monkeypatch.chdir(tmp_path)
    first, urdf = blocks()[:2]
    assert "from_urdf" in urdf
    env: dict = {}
    exec(compile("import cobotraj as ct\n" + urdf, "README.md", "exec"), env)
    assert env["msg"]["joint_names"][0] == "shoulder_pan_joint"
    assert abs(env["traj"].q(0.0) - env["q_now"]).max() < 1e-9
    # The pose path's end: the tool turned a quarter turn about its axis, on the line's end.
    end = env["ur5e"].fk_pose(env["traj"].q(env["traj"].duration))
    assert abs(end - env["poses"][-1]).max() < 1e-6
