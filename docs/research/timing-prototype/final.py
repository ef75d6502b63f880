"""cobotraj timing + repair prototype (research only).  Run:  python docs/research/timing-prototype/final.py

Pipeline (paper structure kept): Cartesian look-ahead (caps + two passes, A_a = 2/3 a_m) -> Tab. 2
segment times -> IK -> per-joint 1-D look-ahead + Tab. 2 -> Eq. 15 (max incl. Cartesian) ->
quintic interpolating B-spline per joint (zero end vel/acc) -> 10 kHz check -> local repair -> global s.
"""
import sys, time
import numpy as np
import cobotraj as ct
sys.path.insert(0, __import__('os').path.dirname(__import__('os').path.abspath(__file__)))
from lib import fk, ik, tab2, two_pass, fit, check, VM, AM, OMEGA, ALPHAJ, QMIN, QMAX

AC = 2.0 / 3.0 * AM            # Cartesian average ACC/DEC acceleration (Correction 1)
AJ = 2.0 / 3.0 * ALPHAJ        # joint average accelerations (paper §3.1, Tab. 2)
C_CORNER = 8.0                 # corner cap: v_c^2 <= a_m * l_in / (K * C_CORNER)
K_CORNER = 0.5                 # |u_out - u_in| above this = sharp corner (90 deg -> 1.414)
NSUB = 8                       # samples per interval for the geometric spline curvature


def spline_curvature(P, nsub=NSUB):
    """Max curvature per interval of the quintic interpolating spline of P in arc length."""
    l = np.linalg.norm(np.diff(P, axis=0), axis=1)
    s = np.r_[0, np.cumsum(l)]
    sp = fit(s, P)
    fr = (np.arange(nsub + 1)) / nsub
    u = (s[:-1, None] + l[:, None] * fr[None, :]).ravel()
    d1 = sp(u, 1); d2 = sp(u, 2)
    k = np.linalg.norm(np.cross(d1, d2), axis=1) / np.maximum(np.linalg.norm(d1, axis=1), 1e-12) ** 3
    return k.reshape(len(l), nsub + 1).max(1)


class Plan:
    def __init__(self, P, c_corner=C_CORNER, share=1.0, mu_c=1.0, eq15_joints=True):
        self.P = P; n = self.n = len(P)
        d = np.diff(P, axis=0); self.l = l = np.linalg.norm(d, axis=1); u = d / l[:, None]
        K = np.zeros(n); K[1:-1] = np.linalg.norm(u[1:] - u[:-1], axis=1)
        lin = np.r_[l[0], l]
        cc = self.corner = K > K_CORNER
        near = cc.copy(); near[1:] |= cc[:-1]; near[:-1] |= cc[1:]
        sols, ok = ik(P); self.Q = Q = sols[int(np.argmax(ok))]     # elbow branch inside the ranges
        self.dq = dq = np.diff(Q, axis=0)
        s1 = dq / l[:, None]
        q1 = np.zeros((n, 4)); q1[1:-1] = 0.5 * (s1[1:] + s1[:-1]); q1[0] = s1[0]; q1[-1] = s1[-1]
        q2 = np.zeros((n, 4)); q2[1:-1] = (s1[1:] - s1[:-1]) / (0.5 * (l[1:] + l[:-1]))[:, None]
        q2[cc] = 0.0
        self.q1 = q1
        # ---- geometric speed caps (v^2) per point
        kint = spline_curvature(P)
        kint[near[:-1] | near[1:]] = 0.0                    # corners get their own rule
        kp = np.zeros(n); kp[:-1] = kint; kp[1:] = np.maximum(kp[1:], kint)
        cap2 = np.full(n, VM ** 2)
        cap2 = np.minimum(cap2, np.where(kp > 1e-12, share * AM / np.maximum(kp, 1e-300), np.inf))
        cap2[cc] = np.minimum(cap2[cc], AM * lin[cc] / (K[cc] * c_corner))
        for j in range(4):
            cap2 = np.minimum(cap2, (OMEGA[j] / np.maximum(np.abs(q1[:, j]), 1e-300)) ** 2)
            cap2 = np.minimum(cap2, AJ[j] / np.maximum(np.abs(q2[:, j]), 1e-300))
        self.cap2 = cap2
        # ---- per segment: A <= AC ; A <= sqrt((mu_c a_m)^2 - (kint v^2)^2) ; |q'|A <= AJ - |q''| v^2
        self.kint = kint; self.mu_c = mu_c
        a1 = np.maximum(np.maximum(np.abs(q1[:-1]), np.abs(q1[1:])), 1e-12)
        a2 = np.maximum(np.abs(q2[:-1]), np.abs(q2[1:]))
        self.jb = (AJ[None, :] / a1).T; self.jm = (a2 / a1).T      # (4, n-1)
        self.eq15_joints = eq15_joints

    def step(self, y, i, f):
        """largest x = v_i^2 (the larger end) with x - y <= 2 l A_i(x)."""
        l = self.l[i]
        x = y + 2 * l * AC * f
        k = self.kint[i]
        if k > 0:
            a = AM * self.mu_c * f; c = 1 + 4 * l * l * k * k
            x = min(x, (y + np.sqrt(max(y * y - c * (y * y - 4 * l * l * a * a), 0.0))) / c)
        return min(x, np.min((y + 2 * l * self.jb[:, i] * f) / (1 + 2 * l * self.jm[:, i])))

    def timing(self, cap2, afac):
        n, l = self.n, self.l
        v2 = cap2.copy(); v2[0] = v2[-1] = 0.0
        for i in range(n - 2, -1, -1):
            v2[i] = min(v2[i], self.step(v2[i + 1], i, afac[i]))
        for i in range(1, n):
            v2[i] = min(v2[i], self.step(v2[i - 1], i - 1, afac[i - 1]))
        v = np.sqrt(v2); hi = np.maximum(v2[:-1], v2[1:])
        A = np.minimum(AC * afac, np.sqrt(np.maximum((AM * self.mu_c * afac) ** 2 - (self.kint * hi) ** 2, 0)))
        A = np.minimum(A, np.min(self.jb * afac[None] - self.jm * hi[None], axis=0))
        A = np.maximum(np.maximum(A, np.abs(v2[1:] - v2[:-1]) / (2 * l) * (1 + 1e-12)), 1e-9)
        Vm = np.maximum(np.sqrt(np.minimum(cap2[:-1], cap2[1:])), np.maximum(v[:-1], v[1:]))  # segment cap
        dTc = tab2(l, v[:-1], v[1:], Vm, A)
        dT = dTc
        self.nbind = 0
        if self.eq15_joints:
            dTj = np.zeros((n - 1, 4))
            for j in range(4):
                w = np.minimum(np.abs(self.q1[:, j]) * v, OMEGA[j])     # IK joint speeds
                s = np.sign(self.dq[:, j]); rev = np.zeros(n, bool)
                rev[1:-1] = (s[1:] * s[:-1] < 0) & self.corner[1:-1]  # Step 1 only at real corners
                w[rev] = 0.0
                L = np.abs(self.dq[:, j])
                w = two_pass(L, w ** 2, np.full(n - 1, AJ[j]))           # only lowers
                dTj[:, j] = tab2(L, w[:-1], w[1:], OMEGA[j], AJ[j])
            dT = np.maximum(dTc, dTj.max(1))                               # Eq. 15
            self.nbind = int(np.sum(dTj.max(1) > dTc * (1 + 1e-12)))
        return np.r_[0.0, np.cumsum(dT)], v

    def run(self, cap2, afac):
        t, v = self.timing(cap2, afac)
        spl = fit(t, self.Q)
        r, d = check(spl, detail=True)
        return t, v, spl, r, d


def repair(pl, t, v, d, cap2, afac, mu=0.995, thresh=1.002, tan_frac=0.6):
    """Per knot interval k with a violation: tool accel split into tangential a_t and the rest a_N at
    the interval's peak sample. Normal-dominated (a_t < 0.6 mu a_m): v^2 at points k, k+1 times
    sqrt((mu a_m)^2 - a_t^2)/a_N. Otherwise v^2 and A both times mu a_m/|a|. Joint accel: both times
    mu/ratio. Speed limits: v^2 times (mu/ratio)^2."""
    n = pl.n
    ts = d['ts']; idx = np.clip(np.searchsorted(t, ts, side='right') - 1, 0, n - 2)
    an = d['an']; ra = an / AM
    at = np.abs(np.sum(d['v'] * d['a'], 1) / np.maximum(d['vn'], 1e-12))
    rqdd = np.max(np.abs(d['qdd']) / ALPHAJ, 1); rv = np.maximum(d['vn'] / VM, np.max(np.abs(d['qd']) / OMEGA, 1))
    fv = np.ones(n - 1); fa = np.ones(n - 1)
    lim = mu * AM
    for k in np.unique(idx[(ra > thresh) | (rqdd > thresh) | (rv > thresh)]):
        m = np.flatnonzero(idx == k); p = m[np.argmax(ra[m])]
        if ra[p] > thresh:
            aN = np.sqrt(max(an[p] ** 2 - at[p] ** 2, 1e-30))
            if at[p] < tan_frac * lim:
                fv[k] = min(fv[k], np.sqrt(lim ** 2 - at[p] ** 2) / aN)
            else:
                fv[k] = min(fv[k], lim / an[p]); fa[k] = min(fa[k], lim / an[p])
        rq = rqdd[m].max()
        if rq > thresh:
            fv[k] = min(fv[k], mu / rq); fa[k] = min(fa[k], mu / rq)
        r2 = rv[m].max()
        if r2 > thresh:
            fv[k] = min(fv[k], (mu / r2) ** 2)
    fp = np.ones(n); fp[:-1] = np.minimum(fp[:-1], fv); fp[1:] = np.minimum(fp[1:], fv)
    return np.minimum(cap2, v ** 2 * fp), np.minimum(afac, fa)


def plan(P, max_refits=4, thresh=1.002, verbose=True, **kw):
    pl = Plan(P, **kw)
    cap2 = pl.cap2.copy(); afac = np.ones(pl.n - 1); hist = []
    for it in range(max_refits + 1):
        t, v, spl, r, d = pl.run(cap2, afac)
        worst = max(r['a'], r['qdd'], r['v'], r['qd'])
        hist.append((round(float(r['T']), 4), round(float(worst), 5)))
        if worst <= thresh or it == max_refits:
            break
        cap2, afac = repair(pl, t, v, d, cap2, afac, thresh=thresh)
    s = max(1.0, np.sqrt(max(r['a'], r['qdd'])), max(r['v'], r['qd'])) * (1 + 1e-6)   # final global scale
    return pl, spl, s, it, hist, t, v


def report(spl, s, rate):
    r, d = check(spl, rate=rate, scale=s, detail=True)
    return r, d


if __name__ == '__main__':
    P = ct.reference_path()
    configs = [('A: 1 refit  (c=8, share=1, mu_c=1)', dict(c_corner=8.0)),
               ('B: 0 refits (c=8, share=0.999, mu_c=0.995)', dict(c_corner=8.0, share=0.999, mu_c=0.995)),
               ('A7.5: 1 refit (c=7.5)', dict(c_corner=7.5))]
    for name, kw in configs:
        t0 = time.perf_counter()
        pl, spl, s, nref, hist, t, v = plan(P, **kw)
        el = time.perf_counter() - t0
        print(name)
        print('   rounds (T, worst ratio):', hist, ' refits=%d  s=%.6f  (python %.2f s)' % (nref, s, el))
        print('   Eq.15 segments where a joint time beats the Cartesian time: %d' % pl.nbind)
        for rate in (10000.0, 100000.0):
            r, d = report(spl, s, rate)
            print('   check @%6.0f Hz: T=%.4f  range=%.4f  qd=%.4f  qdd=%.4f %s  v=%.4f  a=%.5f' % (
                rate, r['T'], r['range'], r['qd'], r['qdd'], np.round(r['qdd_j'], 3), r['v'], r['a']))
        # joint range margin
        q = spl(np.linspace(0, spl.t[-1], 200001))
        print('   q min', np.round(q.min(0), 3), ' q max', np.round(q.max(0), 3))
        print('   max |FK(q(t_i)) - P_i| = %.2e mm' % np.abs(fk(spl(t)) - P).max())
