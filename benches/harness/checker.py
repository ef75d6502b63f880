"""One independent 10 kHz checker, the same for every planner of the harness.

It trusts nothing a planner reports about itself: it samples the planner's q(t) at a fixed rate,
computes the tool motion from ``robot.fk`` of those samples by finite differences (not from the
planner's own Jacobian code), and measures

- the largest ratio of every limit (1.0 means exactly at the limit, > 1 a violation):
  joint range, joint velocity, joint acceleration, tool speed, tool acceleration norm;
- acceleration continuity: the largest jump of the joint acceleration (rad/s^2) and of the
  tool acceleration (mm/s^2) between consecutive samples; a continuous acceleration gives jumps
  that shrink with the sampling step, a discontinuous one (e.g. TOPP-RA's piecewise-constant path
  acceleration) gives jumps of the order of the limit whatever the rate;
- the largest distance of the tool from the input polyline (exact point-to-segment distance).

Only numpy and ``robot.fk`` are needed; scipy's cKDTree, if present, only speeds up the deviation.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

ArrayFn = Callable[[np.ndarray], np.ndarray]


def sample_times(duration: float, rate_hz: float) -> np.ndarray:
    """Times from 0 to ``duration``, both included, at least ``rate_hz`` samples per second."""
    m = int(np.ceil(duration * rate_hz)) + 1
    return np.linspace(0.0, duration, max(m, 3))


def _diff(y: np.ndarray, dt: float) -> np.ndarray:
    """Second-order finite differences along axis 0 (central inside, one-sided at the ends)."""
    return np.gradient(y, dt, axis=0, edge_order=2)


def _segment_distance(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of points x (..., 3) to the segments [a, b] (..., 3), broadcast."""
    ab = b - a
    # Plain sums, not einsum: einsum with broadcasting is ~20x slower here.
    ll = (ab * ab).sum(axis=-1)
    u = ((x - a) * ab).sum(axis=-1) / np.where(ll > 0, ll, 1.0)
    u = np.clip(u, 0.0, 1.0)
    return np.linalg.norm(x - (a + u[..., None] * ab), axis=-1)


def _brute_force_deviation(x: np.ndarray, poly: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """Exact distance of every x to the polyline, all segments, in chunks to bound memory."""
    a, b = poly[:-1], poly[1:]
    out = np.empty(len(x))
    for s in range(0, len(x), chunk):
        xs = x[s : s + chunk, None, :]
        out[s : s + chunk] = _segment_distance(xs, a[None], b[None]).min(axis=1)
    return out


def polyline_deviation(x: np.ndarray, poly: np.ndarray, ks: tuple[int, ...] = (4, 32, 256)) -> np.ndarray:
    """Exact distance of every point of x (m, 3) to the polyline poly (n, 3).

    Fast path: for each point only the segments touching its k nearest vertices are tried. That
    is exact whenever the found distance d <= r_k - L_max/2 (r_k: distance to the k-th nearest
    vertex, L_max: longest segment), because any other segment has both ends at >= r_k and so
    every point on it is at >= r_k - L/2 (triangle inequality through its nearer end). Points
    that fail this proof are tried again with the next, larger k of `ks` (points far from the
    path, e.g. a rest-to-rest move cutting across, need many vertices for the proof), and the
    rest (all points when scipy is missing) get the brute force over all segments, so the answer
    is always exact.
    """
    poly = np.asarray(poly, float)
    x = np.asarray(x, float)
    n = len(poly)
    if n < 2:
        return np.linalg.norm(x - poly[0], axis=1)
    try:
        from scipy.spatial import cKDTree
    except ImportError:
        return _brute_force_deviation(x, poly)
    tree = cKDTree(poly)
    l_max = np.linalg.norm(np.diff(poly, axis=0), axis=1).max()
    d = np.empty(len(x))
    todo = np.arange(len(x))
    for k in ks:
        if k >= n or not len(todo):
            break
        r, idx = tree.query(x[todo], k=k)
        # Segments j-1 and j touch vertex j; clip to the valid range 0 .. n-2.
        seg = np.concatenate([np.clip(idx - 1, 0, n - 2), np.clip(idx, 0, n - 2)], axis=1)
        d[todo] = _segment_distance(x[todo, None, :], poly[seg], poly[seg + 1]).min(axis=1)
        todo = todo[d[todo] > r[:, -1] - 0.5 * l_max]
    if len(todo):
        d[todo] = _brute_force_deviation(x[todo], poly)
    return d


CHUNK = 200_000  # samples per block: bounds the memory of long trajectories (mstraj: minutes)
HALO = 2  # samples either side of a block: the second differences at its edges are then exact


def check(
    q: ArrayFn,
    duration: float,
    robot,
    v_max: float,
    a_max: float,
    path: np.ndarray,
    qd: ArrayFn | None = None,
    qdd: ArrayFn | None = None,
    rate_hz: float = 10_000.0,
) -> dict:
    """Sample a trajectory at ``rate_hz`` and measure it against the limits.

    q, qd, qdd : callables of an array of times (m,) -> (m, p); qd and qdd default to finite
        differences of q (for planners that give positions only).
    robot : ct.Robot; its joint_ranges, v_max and a_max are the joint limits.
    v_max, a_max : tool speed (mm/s) and tool acceleration-norm (mm/s^2) limits.
    path : the input polyline (n, 3), mm.

    The samples are processed in blocks of CHUNK with HALO samples of overlap, which gives the
    same numbers as one pass over all samples (central differences inside, second-order
    one-sided ones at the trajectory's two ends only) in bounded memory.
    """
    t = sample_times(duration, rate_hz)
    dt = t[1] - t[0]
    m = len(t)
    path = np.asarray(path, float)
    lo, hi = np.asarray(robot.joint_ranges, float).T
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    p = len(lo)
    jv = np.broadcast_to(np.asarray(robot.v_max, float), (p,))
    ja = np.broadcast_to(np.asarray(robot.a_max, float), (p,))

    worst = dict.fromkeys(("joint_range", "joint_velocity", "joint_acceleration", "tool_speed",
                           "tool_acceleration", "joint_acc_jump", "tool_acc_jump", "deviation"), 0.0)
    prev = None  # (qdd, a) of the last sample of the previous block, for the jumps across blocks
    for b0 in range(0, m, CHUNK):
        b1 = min(b0 + CHUNK, m)
        e0, e1 = max(b0 - HALO, 0), min(b1 + HALO, m)
        te = t[e0:e1]
        Q = np.asarray(q(te), float)
        QD = np.asarray(qd(te), float) if qd is not None else _diff(Q, dt)
        QDD = np.asarray(qdd(te), float) if qdd is not None else _diff(QD, dt)
        # Tool motion from FK of the sampled joints only (independent of the planner's Jacobians).
        X = np.asarray(robot.fk(Q), float)
        V = _diff(X, dt)
        A = _diff(V, dt)
        inner = slice(b0 - e0, b1 - e0)
        Q, QD, QDD, X, V, A = Q[inner], QD[inner], QDD[inner], X[inner], V[inner], A[inner]
        if prev is not None:  # the step from the previous block's last sample to this one's first
            QDD_j, A_j = np.vstack([prev[0], QDD]), np.vstack([prev[1], A])
        else:
            QDD_j, A_j = QDD, A
        prev = (QDD[-1:], A[-1:])
        for key, val in (
            # |q - centre| / half-width: 1.0 touches a bound of the range.
            ("joint_range", (np.abs(Q - mid) / half).max()),
            ("joint_velocity", (np.abs(QD) / jv).max()),
            ("joint_acceleration", (np.abs(QDD) / ja).max()),
            ("tool_speed", np.linalg.norm(V, axis=1).max() / v_max),
            ("tool_acceleration", np.linalg.norm(A, axis=1).max() / a_max),
            ("joint_acc_jump", np.abs(np.diff(QDD_j, axis=0)).max(initial=0.0)),
            ("tool_acc_jump", np.linalg.norm(np.diff(A_j, axis=0), axis=1).max(initial=0.0)),
            ("deviation", polyline_deviation(X, path).max()),
        ):
            worst[key] = max(worst[key], float(val))
        if b0 == 0:
            x_start = X[0]
        x_end = X[-1]

    ratios = {k: worst[k] for k in ("joint_range", "joint_velocity", "joint_acceleration", "tool_speed",
                                    "tool_acceleration")}
    name = max(ratios, key=ratios.get)
    return {
        "rate_hz": rate_hz,
        "samples": m,
        "limit_ratios": ratios,
        "worst_limit": name,
        "worst_ratio": ratios[name],
        "ok": bool(ratios[name] <= 1.0 + 1e-9),
        "joint_acc_jump_rad_s2": worst["joint_acc_jump"],
        "tool_acc_jump_mm_s2": worst["tool_acc_jump"],
        "max_deviation_mm": worst["deviation"],
        # Does the motion start and end at the path's ends? (a rest-to-rest move may, a
        # path-following one must.)
        "start_error_mm": float(np.linalg.norm(x_start - path[0])),
        "end_error_mm": float(np.linalg.norm(x_end - path[-1])),
    }
