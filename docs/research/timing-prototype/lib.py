"""Prototype library: paper arm kinematics, look-ahead with per-point caps and per-segment
average accelerations, Tab. 2 durations, Eq. 15 timing, quintic fit, 10 kHz check."""
import numpy as np
from scipy.interpolate import make_interp_spline

D = np.array([255.0, 0, 0, 0]); A_ = np.array([0, 257.0, 250.0, 140.0])
ALPHA = np.array([np.pi / 2, 0, 0, 0]); OFF = np.array([0, np.pi / 2, -np.pi / 2, -np.pi / 2])
TOOL = 60.0
QMIN = np.array([-0.75, -0.75, -0.25, -0.25]) * np.pi
QMAX = np.array([0.75, 0.75, 1.25, 1.25]) * np.pi
OMEGA = np.array([2.0, 2.5, 3.0, 3.0])
ALPHAJ = np.array([1.0, 1.2, 1.5, 1.8])
VM, AM = 200.0, 100.0


def fk_dh(q):
    """Generic standard-DH FK (reference), q (N,4) -> (N,3)."""
    q = np.atleast_2d(q)
    out = np.empty((len(q), 3))
    for n, qq in enumerate(q):
        T = np.eye(4)
        for i in range(4):
            th = qq[i] + OFF[i]
            ct_, st = np.cos(th), np.sin(th)
            ca, sa = np.cos(ALPHA[i]), np.sin(ALPHA[i])
            Ti = np.array([[ct_, -st * ca, st * sa, A_[i] * ct_],
                           [st, ct_ * ca, -ct_ * sa, A_[i] * st],
                           [0, sa, ca, D[i]], [0, 0, 0, 1]])
            T = T @ Ti
        out[n] = (T @ np.array([TOOL, 0, 0, 1]))[:3]
    return out


def fk(q):
    """Closed form, vectorised. Radial R and height Z in the arm plane."""
    q = np.atleast_2d(q)
    q1, q2, q3, q4 = q.T
    L4 = A_[3] + TOOL
    R = -A_[1] * np.sin(q2) + A_[2] * np.cos(q2 + q3) + L4 * np.sin(q2 + q3 + q4)
    Z = D[0] + A_[1] * np.cos(q2) + A_[2] * np.sin(q2 + q3) - L4 * np.cos(q2 + q3 + q4)
    return np.stack([R * np.cos(q1), R * np.sin(q1), Z], axis=1)


def ik(P):
    """Pen straight down (q2+q3+q4=0): wrist (origin of frame 3) is 200 mm above the tip."""
    P = np.atleast_2d(P)
    x, y, z = P.T
    q1 = np.arctan2(y, x)
    R = np.hypot(x, y)
    L4 = A_[3] + TOOL
    Zw = z + L4 - D[0]          # wrist height relative to joint 2 axis
    Rw = R
    # R = -a2 sin q2 + a3 cos(q2+q3); Zw = a2 cos q2 + a3 sin(q2+q3)
    # let phi2 = q2 + pi/2 (elevation of link 2), phi3 = q2+q3 (elevation of link 3)
    a2, a3 = A_[1], A_[2]
    c = (Rw ** 2 + Zw ** 2 - a2 ** 2 - a3 ** 2) / (2 * a2 * a3)
    if np.any(np.abs(c) > 1):
        raise ValueError("unreachable")
    # relative angle g = phi3 - phi2 ; cos g = c ; elbow branch: g = -acos(c) (elbow up)
    sols = []
    for sgn in (-1.0, 1.0):
        g = sgn * np.arccos(c)
        phi2 = np.arctan2(Zw, Rw) - np.arctan2(a3 * np.sin(g), a2 + a3 * np.cos(g))
        q2 = phi2 - np.pi / 2
        q3 = (phi2 + g) - q2
        q4 = -(q2 + q3)
        Q = np.stack([q1, q2, q3, q4], axis=1)
        sols.append(Q)
    ok = [np.all((s >= QMIN) & (s <= QMAX)) for s in sols]
    return sols, ok


def tab2(L, Vs, Ve, Vm, A):
    """Tab. 2 segment durations, vectorised; A = average acceleration of the ramps."""
    L = np.asarray(L, float); Vs = np.asarray(Vs, float); Ve = np.asarray(Ve, float)
    Vm = np.broadcast_to(np.asarray(Vm, float), L.shape); A = np.broadcast_to(np.asarray(A, float), L.shape)
    Lb = (2 * Vm ** 2 - Vs ** 2 - Ve ** 2) / (2 * A)
    Va = np.sqrt(np.maximum((2 * A * L + Vs ** 2 + Ve ** 2) / 2, 0))
    Va = np.maximum(Va, np.maximum(Vs, Ve))
    T1 = (2 * Va - Vs - Ve) / A
    T2 = (2 * A * L + (Vm - Vs) ** 2 + (Vm - Ve) ** 2) / (2 * A * Vm)
    return np.where(L <= Lb, T1, T2)


def two_pass(l, cap2, Aseg, v0=0.0, vn=0.0):
    """v_i^2 <= cap2_i ; |v_i^2 - v_{i-1}^2| <= 2 A_i l_i. l, Aseg (n-1,), cap2 (n,)."""
    v2 = cap2.copy()
    v2[0] = min(v2[0], v0 ** 2); v2[-1] = min(v2[-1], vn ** 2)
    step = 2 * Aseg * l
    for i in range(len(v2) - 2, -1, -1):
        m = v2[i + 1] + step[i]
        if v2[i] > m:
            v2[i] = m
    for i in range(1, len(v2)):
        m = v2[i - 1] + step[i - 1]
        if v2[i] > m:
            v2[i] = m
    return np.sqrt(v2)


def fit(t, Q):
    return make_interp_spline(t, Q, k=5, bc_type=([(1, np.zeros(Q.shape[1])), (2, np.zeros(Q.shape[1]))],
                                                   [(1, np.zeros(Q.shape[1])), (2, np.zeros(Q.shape[1]))]))


def check(spl, rate=10000.0, scale=1.0, detail=False):
    """Independent check at `rate` Hz. Returns ratios dict and per-sample arrays."""
    T = spl.t[-1] * scale
    ts = np.arange(0.0, T + 0.5 / rate, 1.0 / rate)
    ts[-1] = min(ts[-1], T)
    u = ts / scale
    q = spl(u); qd = spl(u, 1) / scale; qdd = spl(u, 2) / scale ** 2
    x = fk(q)
    dt = 1.0 / rate
    v = np.gradient(x, dt, axis=0, edge_order=2)
    a = np.zeros_like(x)
    a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt ** 2
    a[0] = a[1]; a[-1] = a[-2]
    vn = np.linalg.norm(v, axis=1); an = np.linalg.norm(a, axis=1)
    r = dict(
        range=float(max(np.max((q - QMAX) / (QMAX - QMIN)), np.max((QMIN - q) / (QMAX - QMIN)))),
        qd=float(np.max(np.abs(qd) / OMEGA)),
        qdd=float(np.max(np.abs(qdd) / ALPHAJ)),
        qdd_j=np.max(np.abs(qdd) / ALPHAJ, axis=0),
        v=float(vn.max() / VM), a=float(an.max() / AM), T=T)
    if detail:
        return r, dict(ts=ts, q=q, qd=qd, qdd=qdd, x=x, v=v, a=a, vn=vn, an=an)
    return r
