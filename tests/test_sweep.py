"""Never over a limit: a seeded random sweep of paths and limits, every returned trajectory
checked by the independent 10 kHz checker (helpers.py), every failure a PlanningError with
a message.

COBOTRAJ_SWEEP_N paths (default 200) from case COBOTRAJ_SWEEP_START (default 0; a multiple of
25), seed COBOTRAJ_SWEEP_SEED (default 7). Case i is drawn from its own generator (seed, i), so
any case can be rebuilt alone with `sweep_case(seed, i)` and a long sweep can be run in pieces.
With COBOTRAJ_SWEEP_FAILURES=<dir>, every violation and unexpected error is saved there as an
.npz reproducer (points, limits, what went wrong). The large run:

    COBOTRAJ_SWEEP_N=100000 COBOTRAJ_SWEEP_FAILURES=/tmp/sweep pytest tests/test_sweep.py -s
"""

from __future__ import annotations

import collections
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

import cobotraj as ct
from helpers import DUPLICATE_MM, exact_span_max, independent_check

ARM = ct.Robot.paper_arm(tool_length=60.0)
# Paths in one plan_batch call share their limits.
BATCH = 25
# The checker's tolerances: joint bounds are exact per span; the tool's speed, acceleration and
# jerk are enclosed (certified <= 1 is <= 1) and checked here by finite differences of FK
# positions, whose rounding (~1e-13 mm over dt^2 at 10 kHz) is up to 1e-3 of the smallest
# limits the sweep draws (1e-2 mm/s^2).
EXACT, SAMPLED = 1 + 1e-9, 1 + 1e-3


def sweep_limits(seed: int, batch: int) -> dict[str, Any]:
    """The limits of one batch: tool speed 5-1000 mm/s and acceleration 5-3000 mm/s², at times
    a tool jerk limit, joint jerk limits, l_step; one batch in a hundred at an extreme."""
    rng = np.random.default_rng([seed, 1, batch])
    kw: dict[str, Any] = {"v_max": 10 ** rng.uniform(0.7, 3.0), "a_max": 10 ** rng.uniform(0.7, 3.5)}
    if rng.random() < 0.01:
        kw["v_max"], kw["a_max"] = rng.choice([1e-2, 1e4]), rng.choice([1e-2, 1e5])
    if rng.random() < 0.2:
        kw["j_max"] = 10 ** rng.uniform(1.5, 5.0)
    if rng.random() < 0.2:
        kw["joint_j_max"] = 10 ** rng.uniform(0.0, 3.0)
    if rng.random() < 0.2:
        kw["l_step"] = 10 ** rng.uniform(-0.5, 1.5)
    return kw


def sweep_case(seed: int, i: int) -> np.ndarray:
    """Path i of the sweep: 5-40 points of lines, corners (sharp, shallow, within 1e-9 rad of
    straight), 180° reversals, arcs of 0.01-2 mm segments, repeated points and sub-micron
    steps, in a plane or a ramp at some height; clipped into the reachable annulus in front of
    the arm, except for one path in thirty, shifted anywhere (near the base axis, behind the
    arm, out of reach)."""
    rng = np.random.default_rng([seed, 0, i])
    n = int(rng.integers(5, 41))
    r0, phi0 = rng.uniform(260.0, 440.0), rng.uniform(-0.9, 0.9)
    pts = [np.array([r0 * np.cos(phi0), r0 * np.sin(phi0)])]
    heading = rng.uniform(-np.pi, np.pi)

    def line(length: float, steps: int) -> None:
        d = np.array([np.cos(heading), np.sin(heading)])
        pts.extend(pts[-1] + length * (k / steps) * d for k in range(1, steps + 1))

    while len(pts) < n:
        kind = rng.choice(["line", "corner", "shallow", "straight", "reverse", "arc", "repeat", "tiny"],
                          p=[0.2, 0.2, 0.1, 0.05, 0.1, 0.2, 0.1, 0.05])  # fmt: skip
        if kind == "repeat":
            pts.append(pts[-1].copy())
            continue
        if kind == "tiny":  # below, at and above the 1e-6 mm merge distance
            line(rng.choice([3e-7, 1e-6, 3e-6, 1e-4]), 1)
            continue
        if kind == "arc":
            radius = 10 ** rng.uniform(0.5, 2.0)
            seg = rng.choice([0.01, 0.05, 0.3, 1.0, 2.0])
            sweep = rng.uniform(0.1, 3.0) * rng.choice([-1, 1])
            m = int(min(n - len(pts), max(2, abs(sweep) * radius / seg)))
            side = np.sign(sweep)
            centre = pts[-1] + radius * side * np.array([-np.sin(heading), np.cos(heading)])
            a0 = np.arctan2(*(pts[-1] - centre)[::-1])
            sweep = side * min(abs(sweep), m * seg / radius)
            for k in range(1, m + 1):
                a = a0 + sweep * k / m
                pts.append(centre + radius * np.array([np.cos(a), np.sin(a)]))
            heading += sweep
            continue
        heading += {
            "line": 0.0,
            "corner": rng.choice([-1, 1]) * rng.uniform(0.3, 2.9),
            "shallow": rng.choice([-1, 1]) * rng.uniform(0.01, 0.3),
            "straight": rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -9),
            "reverse": np.pi,
        }[kind]
        line(10 ** rng.uniform(-1.0, 2.0), int(rng.integers(1, 4)))
    xy = np.array(pts[:n])
    if rng.random() < 1 / 30:  # anywhere, near the base axis and out of reach included
        xy += rng.uniform(-500.0, 200.0, 2) * [1.0, 1.5]
    else:
        r = np.clip(np.hypot(xy[:, 0], xy[:, 1]), 230.0, 470.0)
        phi = np.clip(np.arctan2(xy[:, 1], xy[:, 0]), -np.pi / 3, np.pi / 3)
        xy = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    z = np.full(n, rng.uniform(-60.0, 120.0) if rng.random() < 0.5 else 0.0)
    if rng.random() < 0.2:
        z += np.linspace(0.0, rng.uniform(-40.0, 40.0), n)
    return np.column_stack([xy, z])


def check(traj: ct.Trajectory, points: np.ndarray, kw: dict[str, Any]) -> tuple[dict[str, float], list[str]]:
    """The independent checker's ratios (plus joint and tool jerk where limited) and every
    problem found: a ratio over its tolerance, a NaN or inf in any output, a missed point."""
    r = independent_check(traj, ARM, kw["v_max"], kw["a_max"])
    ratios = {k: r[k] for k in ("qd", "qdd", "v", "a")}
    ratios["range_over"] = r["range_over"]
    bs = traj.to_scipy()
    if "joint_j_max" in kw:
        t = np.linspace(0.0, traj.duration, int(min(400_000, np.ceil(traj.duration * 10_000.0))) + 1)
        r3 = np.abs(bs(t, 3)) / kw["joint_j_max"]
        ratios["qddd"] = float(r3.max())
        if ratios["qddd"] > EXACT:
            # A float q''' rounds by up to 1 % on spans of microseconds (case 64212): the spans
            # of the samples over the limit are evaluated again exactly.
            over = {(int(np.searchsorted(bs.t, t[i], side="right")), j): (t[i], j) for i, j in zip(*np.nonzero(r3 > EXACT))}
            exact = [exact_span_max(bs, ti, j, 3) / kw["joint_j_max"] for ti, j in list(over.values())[:20]]
            ratios["qddd"] = max(float(r3[r3 <= EXACT].max(initial=0.0)), *exact)
    if "j_max" in kw:
        # Third differences at 2 kHz: at 10 kHz the rounding of the FK (~1e-13 mm) divided by
        # dt³ is ~0.5 mm/s³, a false 0.1 % over a 300 mm/s³ limit.
        t = np.linspace(0.0, traj.duration, int(min(400_000, np.ceil(traj.duration * 2_000.0))) + 1)
        x, dt = ARM.fk(bs(t)), t[1] - t[0]
        jerk = np.linalg.norm(x[3:] - 3 * x[2:-1] + 3 * x[1:-2] - x[:-3], axis=1) / dt**3
        ratios["j"] = float(jerk.max() / kw["j_max"])
    problems = [f"{k} ratio {v:.6g}" for k, v in ratios.items()
                if k != "range_over" and v > (EXACT if k in ("qd", "qdd", "qddd") else SAMPLED)]  # fmt: skip
    if ratios["range_over"] > 1e-12:  # RANGE_SLACK_RAD: a point on a bound, fitted to rounding
        problems.append(f"joint range exceeded by {ratios['range_over']:.3g} rad")
    outputs = {"knots": traj.knots, "control_points": traj.control_points, "times": traj.times,
               "planned_times": traj.planned_times, "lookahead_speeds": traj.lookahead_speeds}  # fmt: skip
    problems += [f"non-finite {name}" for name, a in outputs.items() if not np.all(np.isfinite(a))]
    if not np.all(np.isfinite(list(traj.report()["limit_ratios"].values()))):
        problems.append("non-finite report")
    miss = float(np.max(np.linalg.norm(ARM.fk(bs(traj.times)) - points, axis=1)))
    # A merged point is up to DUPLICATE_MM from its twin; the smoothing moves a planned point
    # by at most SMOOTH_SHARE of the tolerance.
    if not miss <= ct.SMOOTH_SHARE * kw.get("tolerance", ct.DEFAULT_TOLERANCE_MM) + DUPLICATE_MM + 1e-9:
        problems.append(f"misses an input point by {miss:.3g} mm")
    return ratios, problems


def test_random_sweep_never_exceeds_a_limit():
    n = int(os.environ.get("COBOTRAJ_SWEEP_N", "200"))
    first = int(os.environ.get("COBOTRAJ_SWEEP_START", "0"))
    assert first % BATCH == 0, f"COBOTRAJ_SWEEP_START must be a multiple of {BATCH}"
    seed = int(os.environ.get("COBOTRAJ_SWEEP_SEED", "7"))
    out_dir = os.environ.get("COBOTRAJ_SWEEP_FAILURES")
    outcomes: collections.Counter[str] = collections.Counter()
    worst: dict[str, tuple[float, int]] = {}
    bad: list[str] = []
    start = time.monotonic()
    for b in range(first // BATCH, (first + n + BATCH - 1) // BATCH):
        kw = sweep_limits(seed, b)
        cases = list(range(b * BATCH, min(first + n, (b + 1) * BATCH)))
        paths = [sweep_case(seed, i) for i in cases]
        results = ct.plan_batch(paths, ARM, threads=1, errors="return", **kw)
        for i, pts, res in zip(cases, paths, results):
            if isinstance(res, ct.Trajectory):
                ratios, problems = check(res, pts, kw)
                outcomes["planned"] += 1
                for k, v in ratios.items():
                    if v > worst.get(k, (-np.inf, -1))[0]:
                        worst[k] = (v, i)
            elif isinstance(res, ct.InternalError) or not isinstance(res, ct.PlanningError) or not str(res):
                problems = [f"{type(res).__name__}: {res!r}"]
            else:
                outcomes[type(res).__name__] += 1
                problems = []
            if problems:
                bad.append(f"case {i}: " + "; ".join(problems))
                if out_dir:
                    Path(out_dir).mkdir(parents=True, exist_ok=True)
                    np.savez(Path(out_dir) / f"seed{seed}_case{i}.npz", points=pts, limits=json.dumps(kw),
                             problems=json.dumps(problems), seed=seed, case=i)  # fmt: skip
        if (b + 1) % 80 == 0:
            summary = {k: f"{v:.6g} (case {i})" for k, (v, i) in worst.items()}
            print(f"[{time.monotonic() - start:6.0f} s] cases {first}-{cases[-1]}: {dict(outcomes)}; worst {summary}; {len(bad)} bad", flush=True)
    summary = {k: f"{v:.6g} (case {i})" for k, (v, i) in worst.items()}
    print(f"\nsweep seed {seed}, cases {first}-{first + n - 1} in {time.monotonic() - start:.0f} s: {dict(outcomes)}; worst {summary}; {len(bad)} bad")
    assert not bad, "\n".join(bad[:20])
    # The sweep must mostly plan, or it checks little.
    assert outcomes["planned"] >= 0.8 * n, outcomes


def test_checker_rounding_at_a_tiny_acceleration_limit_regression():
    """Case 19702 of seed 7 (a_max 0.01 mm/s², certified tool acceleration 0.999): at 10 kHz
    the checker's second differences of FK positions read 1.0023, their own rounding (about
    8 eps max|x| / dt², 0.5 % of that limit), not the trajectory's; at 3 and 1 kHz they read
    0.99917 and 0.99898. The checker now lowers its rate below such limits."""
    kw = sweep_limits(7, 19702 // BATCH)
    assert kw["a_max"] == 0.01
    pts = sweep_case(7, 19702)
    traj = ct.plan(pts, ARM, **kw)
    assert traj.report()["limit_ratios"]["tool_acceleration"] <= 1.0
    ratios, problems = check(traj, pts, kw)
    assert not problems, problems
    assert 0.99 < ratios["a"] <= SAMPLED


def test_microsecond_spans_checked_and_certified_exactly_regression():
    """Case 64212 of seed 7 (joint jerk limit 1.15 rad/s³, a trajectory stretched 7.66 times
    with spans of 27.6 µs). On its worst span a float third derivative rounds by about 1 %:
    scipy's read 1.0121 where exact rational arithmetic on the same knots and control points
    gives 0.99859, and the certificate's own float evaluation gave 0.9985015, below that. The
    checker now evaluates such spans again exactly, and the certificate adds the evaluation's
    rounding bound to every joint value, so its ratio is at least the exact maximum. Its
    microsecond spans come from a 1e-4 mm segment, which the default tolerance now absorbs
    (then the spans last 0.23 s): at 0.0049 mm the segment is above ABSORB_SHARE of it and
    stays (spans of 28.6 µs, scipy 1.0080 against 0.99860 exactly)."""
    kw = sweep_limits(7, 64212 // BATCH)
    pts = sweep_case(7, 64212)
    assert 0.0049 * ct.ABSORB_SHARE < 1e-4 == np.sort(np.linalg.norm(np.diff(pts, axis=0), axis=1))[0].round(12)
    traj = ct.plan_batch([pts], ARM, threads=1, errors="return", tolerance=0.0049, **kw)[0]
    assert isinstance(traj, ct.Trajectory)
    worst = traj.report()["binding"]["joint_jerk"]
    bs = traj.to_scipy()
    exact = exact_span_max(bs, worst["time"], worst["joint"], 3) / kw["joint_j_max"]
    assert 0.998 < exact <= worst["ratio"] <= 1.0
    span = int(np.searchsorted(bs.t, worst["time"], side="right")) - 1
    t = np.linspace(bs.t[span], bs.t[span + 1], 20_001)
    floated = float(np.max(np.abs(bs(t, 3)[:, worst["joint"]]))) / kw["joint_j_max"]
    assert abs(floated - exact) > 1e-3  # the float rounding the checker must not trust
    ratios, problems = check(traj, pts, kw)
    assert not problems, problems
