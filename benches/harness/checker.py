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


def polyline_deviation(x: np.ndarray, poly: np.ndarray, k: int = 4) -> np.ndarray:
    """Exact distance of every point of x (m, 3) to the polyline poly (n, 3).

    Fast path: for each point only the segments touching its k nearest vertices are tried. That
    is exact whenever the found distance d <= r_k - L_max/2 (r_k: distance to the k-th nearest
    vertex, L_max: longest segment), because any other segment has both ends at >= r_k and so
    every point on it is at >= r_k - L/2 (triangle inequality through its nearer end). Points
    that fail this proof (and all points when scipy is missing) get the brute force over all
    segments, so the answer is always exact.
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
    k = min(k, n)
    r, idx = cKDTree(poly).query(x, k=k)
    r, idx = r.reshape(len(x), k), idx.reshape(len(x), k)
    # Segments j-1 and j touch vertex j; clip to the valid range 0 .. n-2.
    seg = np.concatenate([np.clip(idx - 1, 0, n - 2), np.clip(idx, 0, n - 2)], axis=1)
    d = _segment_distance(x[:, None, :], poly[seg], poly[seg + 1]).min(axis=1)
    l_max = np.linalg.norm(np.diff(poly, axis=0), axis=1).max()
    unproven = d > r[:, -1] - 0.5 * l_max
    if k < n and unproven.any():
        d[unproven] = _brute_force_deviation(x[unproven], poly)
    return d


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
    """
    t = sample_times(duration, rate_hz)
    dt = t[1] - t[0]
    Q = np.asarray(q(t), float)
    QD = np.asarray(qd(t), float) if qd is not None else _diff(Q, dt)
    QDD = np.asarray(qdd(t), float) if qdd is not None else _diff(QD, dt)

    lo, hi = np.asarray(robot.joint_ranges, float).T
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    jv = np.broadcast_to(np.asarray(robot.v_max, float), Q.shape[1:])
    ja = np.broadcast_to(np.asarray(robot.a_max, float), Q.shape[1:])

    # Tool motion from FK of the sampled joints only (independent of the planner's Jacobians).
    X = np.asarray(robot.fk(Q), float)
    V = _diff(X, dt)
    A = _diff(V, dt)
    speed = np.linalg.norm(V, axis=1)
    acc = np.linalg.norm(A, axis=1)

    ratios = {
        # |q - centre| / half-width: 1.0 touches a bound of the range.
        "joint_range": float((np.abs(Q - mid) / half).max()),
        "joint_velocity": float((np.abs(QD) / jv).max()),
        "joint_acceleration": float((np.abs(QDD) / ja).max()),
        "tool_speed": float(speed.max() / v_max),
        "tool_acceleration": float(acc.max() / a_max),
    }
    worst = max(ratios, key=ratios.get)
    dev = polyline_deviation(X, path)
    return {
        "rate_hz": rate_hz,
        "samples": len(t),
        "limit_ratios": ratios,
        "worst_limit": worst,
        "worst_ratio": ratios[worst],
        "ok": bool(ratios[worst] <= 1.0 + 1e-9),
        "joint_acc_jump_rad_s2": float(np.abs(np.diff(QDD, axis=0)).max()),
        "tool_acc_jump_mm_s2": float(np.linalg.norm(np.diff(A, axis=0), axis=1).max()),
        "max_deviation_mm": float(dev.max()),
        # Does the motion start and end at the path's ends? (a rest-to-rest move may, a
        # path-following one must.)
        "start_error_mm": float(np.linalg.norm(X[0] - path[0])),
        "end_error_mm": float(np.linalg.norm(X[-1] - path[-1])),
    }
