//! Real roots of a low-degree polynomial on `[0, 1]`, for the exact joint extrema of
//! [`super`]: the extrema of each span come from the roots of the next derivative.
//!
//! Isolation by monotone pieces, no sampling: if `p'` changes sign only at the sorted points
//! `x_1 < .. < x_m` of `(0, 1)`, then `p` is monotone on every piece `[0, x_1], .., [x_m, 1]` and
//! has at most one root in each, which exists exactly when `p` changes sign across the piece.
//! A chain `p_4 = S''''`, `p_3 = S'''`, .. , `p_1 = S'` therefore isolates every root level by
//! level, each level split by the roots of the one below (the linear `p_4` needs no split).
//! Inside a piece the root is polished by Newton's method kept inside the shrinking bracket
//! (bisection whenever a step would leave it), so it always ends.
//!
//! A root where `p` touches zero without changing sign (a double root) is not reported: there
//! the antiderivative is monotone, so it is not an extremum and the certificate does not need it.

use crate::tolerances::ROOT_TOL_X;

/// At most this many roots: the degree of the highest polynomial of the chain (`S'`, quartic).
pub(super) const MAX_ROOTS: usize = 4;

/// Iteration cap of the safeguarded Newton: bisection alone reaches `ROOT_TOL_X` in 52 steps,
/// so the cap is never what stops it; it only bounds the loop.
const ROOT_MAX_ITERATIONS: usize = 100;

/// Up to [`MAX_ROOTS`] sorted points of `(0, 1)`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Roots {
    n: usize,
    x: [f64; MAX_ROOTS],
}

impl Roots {
    pub(super) fn as_slice(&self) -> &[f64] {
        &self.x[..self.n]
    }

    fn push(&mut self, x: f64) {
        // At most one root per monotone piece and at most MAX_ROOTS pieces (see `sign_changes`),
        // so the guard never drops a root; it only keeps the write in bounds.
        if self.n < MAX_ROOTS {
            self.x[self.n] = x;
            self.n += 1;
        }
    }
}

/// `p(x)` for ascending coefficients `c` (Horner).
#[inline]
pub(super) fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// `p(x)` and `p'(x)` in one Horner pass.
#[inline]
fn horner_with_derivative(c: &[f64], x: f64) -> (f64, f64) {
    let mut p = 0.0;
    let mut dp = 0.0;
    for &ci in c.iter().rev() {
        dp = dp * x + p;
        p = p * x + ci;
    }
    (p, dp)
}

/// The points of `(0, 1)` where `p` (ascending coefficients `c`, degree ≤ [`MAX_ROOTS`]) changes
/// sign, given `splits`: the sorted points of `(0, 1)` where `p'` changes sign (at most
/// `deg p - 1` of them). A split point where `p` is exactly zero is reported too (it may be a
/// sign change that the pieces on either side cannot see).
pub(super) fn sign_changes(c: &[f64], splits: &[f64]) -> Roots {
    let mut out = Roots::default();
    let (mut a, mut fa) = (0.0, horner(c, 0.0));
    for &b in splits.iter().chain(std::iter::once(&1.0)) {
        let fb = horner(c, b);
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            out.push(polish(c, a, b, fa < 0.0));
        } else if fb == 0.0 && b < 1.0 {
            out.push(b);
        }
        (a, fa) = (b, fb);
    }
    out
}

/// The root of the monotone `p` in `(a, b)`, where `p` changes sign (`neg_at_a`: `p(a) < 0`):
/// Newton from the midpoint, a step that would leave the bracket replaced by bisection.
fn polish(c: &[f64], a: f64, b: f64, neg_at_a: bool) -> f64 {
    let (mut lo, mut hi) = (a, b);
    let mut x = 0.5 * (a + b);
    for _ in 0..ROOT_MAX_ITERATIONS {
        let (f, df) = horner_with_derivative(c, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == neg_at_a {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - f / df;
        // Also catches df = 0 (the step is then inf or NaN, and the comparison false).
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - x).abs() <= ROOT_TOL_X || hi - lo <= ROOT_TOL_X {
            return next;
        }
        x = next;
    }
    x
}

/// The candidate extremum points of one column on one span, in the normalised variable
/// `x = tau / h` of `[0, 1]`, from the span's monomial coefficients `c` in `tau` (as
/// `QuinticSpline::span_polynomial` gives them): where `need[r]`, the extrema of `S^(r)`, i.e.
/// the roots of `S'` (position), `S''` (velocity), `S'''` (acceleration), `S''''` (jerk). The
/// chain is followed only as far down as the lowest level needed. Each is pushed through
/// `push`; the span ends are the caller's.
pub(super) fn extremum_candidates(c: &[f64; 6], h: f64, need: [bool; 4], mut push: impl FnMut(f64)) {
    let Some(lowest) = need.iter().position(|&n| n) else {
        return;
    };
    // Coefficients in x: a_k = c_k h^k (x on [0, 1] keeps every root-finding tolerance absolute).
    let mut a = [0.0; 6];
    let mut hk = 1.0;
    for (ak, &ck) in a.iter_mut().zip(c) {
        *ak = ck * hk;
        hk *= h;
    }
    // d^r/dx^r of sum a_k x^k, ascending coefficients; roots[r]: the extrema of S^(r).
    let mut roots = [Roots::default(); 4];
    roots[3] = sign_changes(&[24.0 * a[4], 120.0 * a[5]], &[]);
    if lowest <= 2 {
        roots[2] = sign_changes(&[6.0 * a[3], 24.0 * a[4], 60.0 * a[5]], roots[3].as_slice());
    }
    if lowest <= 1 {
        roots[1] = sign_changes(&[2.0 * a[2], 6.0 * a[3], 12.0 * a[4], 20.0 * a[5]], roots[2].as_slice());
    }
    if lowest == 0 {
        roots[0] = sign_changes(&[a[1], 2.0 * a[2], 3.0 * a[3], 4.0 * a[4], 5.0 * a[5]], roots[1].as_slice());
    }
    for (r, found) in roots.iter().enumerate() {
        if need[r] {
            found.as_slice().iter().for_each(|&x| push(x));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Roots of `prod (x - r_i)`, all distinct and inside (0, 1), found to a few ulps.
    #[test]
    fn certify_roots_of_products() {
        let cases: [&[f64]; 4] = [&[0.3], &[0.1, 0.9], &[0.2, 0.5, 0.51], &[0.05, 0.3, 0.6, 0.95]];
        for roots in cases {
            // Expand prod (x - r) into ascending coefficients.
            let mut c = vec![1.0];
            for &r in roots {
                let mut next = vec![0.0; c.len() + 1];
                for (i, &ci) in c.iter().enumerate() {
                    next[i] -= r * ci;
                    next[i + 1] += ci;
                }
                c = next;
            }
            // The splits: sign changes of p', found by the same chain.
            let dc: Vec<f64> = c.iter().enumerate().skip(1).map(|(i, &ci)| i as f64 * ci).collect();
            let ddc: Vec<f64> = dc.iter().enumerate().skip(1).map(|(i, &ci)| i as f64 * ci).collect();
            let dddc: Vec<f64> = ddc.iter().enumerate().skip(1).map(|(i, &ci)| i as f64 * ci).collect();
            let r3 = sign_changes(&dddc, &[]);
            let r2 = sign_changes(&ddc, r3.as_slice());
            let r1 = sign_changes(&dc, r2.as_slice());
            let found = sign_changes(&c, r1.as_slice());
            assert_eq!(found.as_slice().len(), roots.len(), "{roots:?}: {found:?}");
            for (f, r) in found.as_slice().iter().zip(roots) {
                assert!((f - r).abs() < 1e-12, "{roots:?}: found {f}, want {r}");
            }
        }
    }

    /// A double root (no sign change) is not an extremum of the antiderivative and is skipped;
    /// a constant has no roots; an exact zero at a split is reported.
    #[test]
    fn certify_roots_degenerate() {
        // (x - 0.5)^2: p' = 2x - 1 changes sign at 0.5, where p is exactly 0.
        let sq = [0.25, -1.0, 1.0];
        let split = sign_changes(&[-1.0, 2.0], &[]);
        assert_eq!(split.as_slice(), &[0.5]);
        assert_eq!(sign_changes(&sq, split.as_slice()).as_slice(), &[0.5]);
        assert!(sign_changes(&[3.0], &[]).as_slice().is_empty());
        assert!(sign_changes(&[0.0, 0.0], &[]).as_slice().is_empty());
    }
}
