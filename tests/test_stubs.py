"""The hand-written stubs of the native module match it (mypy.stubtest)."""

import subprocess
import sys

import pytest

pytest.importorskip("mypy")


def test_stubtest_core():
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "cobotraj._core", "--ignore-missing-stub"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr
