"""Smoke runs of the peer benchmark harness (benches/harness/run.py --quick): it completes and
writes its table and JSON, cobotraj's rows pass the harness's independent checker, and an
optional peer that is not installed (CI installs none of toppra, ruckig, roboticstoolbox) is
listed as skipped with the reason instead of breaking the run."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / "benches" / "harness" / "run.py"
# import name -> the planner label the harness gives the peer
PEERS = {"toppra": "TOPP-RA", "ruckig": "Ruckig", "roboticstoolbox": "RTB"}

# Runs run.py with some imports made to fail, as on a machine without those packages.
BLOCKED_RUN = """
import runpy, sys
BLOCKED = set(sys.argv[1].split(","))
class Missing:
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}")
        return None
sys.meta_path.insert(0, Missing())
script = sys.argv[2]
sys.argv = sys.argv[2:]
runpy.run_path(script, run_name="__main__")
"""


def _rebuilt_under_us(proc: subprocess.CompletedProcess) -> bool:
    """Did the run die because cobotraj's extension was being reinstalled at that moment (pip
    install -e . replaces _core*.so, and the Python side may be a step ahead of it)? Then the
    import fails, the module lacks a name for a moment, or the mapped library is cut short
    (SIGBUS); any other failure is a real one."""
    last = (proc.stderr.strip().splitlines() or [""])[-1]
    broken_import = last.startswith(("ImportError", "ModuleNotFoundError")) and "cobotraj" in last
    half_updated = last.startswith("AttributeError") and "cobotraj._core" in last
    return broken_import or half_updated or "undefined symbol" in last or proc.returncode == -7


def _harness(out: Path, *args: str, blocked: tuple[str, ...] = ()) -> dict:
    cmd = [sys.executable, str(RUN), "--quick", "--out", str(out), *args]
    if blocked:
        cmd = [sys.executable, "-c", BLOCKED_RUN, ",".join(blocked), *cmd[1:]]
    for attempt in range(3):
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
        if proc.returncode == 0 or not _rebuilt_under_us(proc) or attempt == 2:
            break
        time.sleep(15)
    assert proc.returncode == 0, f"harness failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
    assert (out / "harness.md").is_file()
    return json.loads((out / "harness.json").read_text())


def _check_cobotraj_and_skips(res: dict, out: Path, missing: set[str]) -> None:
    rows, skipped = res["peers"]["rows"], res["peers"]["skipped"]
    ours = [r for r in rows if r["planner"] == "cobotraj"]
    assert ours, "no cobotraj row"
    for r in ours:
        assert r["check"]["ok"], (r["shape"], r["check"]["limit_ratios"])
        assert max(r["check"]["limit_ratios"].values()) <= 1.0 + 1e-9
    md = (out / "harness.md").read_text()
    for module, label in PEERS.items():
        if module in missing:
            assert not [r for r in rows if r["planner"] == label], f"{label} ran although {module} is missing"
            reasons = [s["reason"] for s in skipped if s["planner"] == label]
            assert reasons and all("missing" in s for s in reasons), (label, reasons)
            assert f"- {label} " in md.split("## Skipped", 1)[1]
        else:
            assert [r for r in rows if r["planner"] == label], f"{label} is installed but has no row"


def test_quick_run(tmp_path: Path) -> None:
    """The whole quick run with whatever peers this environment has."""
    res = _harness(tmp_path)
    missing = {m for m in PEERS if importlib.util.find_spec(m) is None}
    _check_cobotraj_and_skips(res, tmp_path, missing)

    for s in res["grid_search"]:
        if "toppra" in missing:
            assert "missing" in s["skipped"]
        else:
            assert s["steps"] and s["steps"][0]["gridpoints"] == 686
    b = res["batch"]
    assert b["paths"] == 50 and b["identical_results"] and b["speedup"] > 0
    sc = res["scaling"]
    assert [r["n"] for r in sc["rows"]] == [100, 1_000, 10_000]
    for r in sc["rows"]:
        assert 0 < r["memory"]["baseline_mb"] <= r["memory"]["peak_mb"] < 4096
    if importlib.util.find_spec("matplotlib") is not None:
        for name in res["figures"]:
            assert (tmp_path / name).stat().st_size > 0
        assert {"time_ratios.png", "limit_ratios.png", "scaling.png"} <= set(res["figures"])


def test_missing_peers_are_skipped(tmp_path: Path) -> None:
    """The peer section as on a machine without any optional peer (as in CI), whatever is
    installed here."""
    res = _harness(tmp_path, "--sections", "peers", blocked=tuple(PEERS))
    _check_cobotraj_and_skips(res, tmp_path, set(PEERS))
