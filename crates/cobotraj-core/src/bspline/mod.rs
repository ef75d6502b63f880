//! Stage 5: the quintic B-spline fit of the joint trajectories (paper §3.2, Eqs. 16-22).
//!
//! For every column (joint) the degree-5 B-spline through `(t_i, q_i)`, `i = 0..n`, with the
//! velocity and acceleration prescribed at both ends, exactly as
//! `scipy.interpolate.make_interp_spline(t, q, k=5, bc_type=([(1, v0), (2, a0)], [(1, v1), (2, a1)]))`
//! builds it:
//!
//! * knots `t_0` six-fold, the interior times `t_1 .. t_(n-2)`, `t_(n-1)` six-fold: `n + 10` knots
//!   and `n + 4` control points. This is the paper's knot vector (the normalised `u_i` defined
//!   after Eq. 17) scaled back from `[0, 1]` to time — the same spline, with derivatives directly in time.
//! * `n` interpolation rows (Eq. 18) plus the four end rows of Eq. 22, ordered as scipy orders
//!   them: `q'(t_0)`, `q''(t_0)`, the `n` values, `q'(t_(n-1))`, `q''(t_(n-1))`. In that order
//!   the collocation matrix has two sub- and two super-diagonals only.
//! * the banded matrix is the same for every column, so it is factored once ([`banded`], LAPACK
//!   `dgbtf2`) and all columns are solved as one multi-column right-hand side. No dense matrix.
//!
//! Evaluation is de Boor's: span search (binary, with a fast path for sorted times), the
//! Cox–de Boor triangle of the non-zero basis functions of every degree 0..5 on the span
//! (Eqs. 16-17), and the derivative control points of Eq. 21, so that the `r`-th derivative is
//! the degree-`(5-r)` sum of Eq. 20. Everything that depends only on the span (reciprocal knot
//! differences, derivative control points) is computed once per span visited.

pub mod banded;

use crate::error::{PlanError, Result};
use banded::BandMatrix;

/// The degree `k` of the spline.
pub const DEGREE: usize = 5;
const K: usize = DEGREE;
/// Number of basis functions that are non-zero on one span (the order `k + 1`).
const ORDER: usize = K + 1;
/// Lower and upper bandwidth of the collocation matrix in scipy's row order. scipy hands LAPACK
/// `kl = ku = k`; the entries outside our narrower band are exact zeros there, so partial
/// pivoting picks the same rows.
const KL: usize = 2;
const KU: usize = 2;

/// The Cox–de Boor triangle on span `l`: `tri[d][i] = N_(l-d+i, d)(x)`, `0 <= i <= d <= k`.
/// Also used, per column, for the derivative control points: `dcp[r][i] = d^(r)_(l-k+r+i)`.
type Table = [[f64; ORDER]; ORDER];

/// One degree-5 B-spline per column, on a common knot vector.
///
/// Outside `[t_0, t_(n-1)]` every evaluation is *clamped*: it returns the value and derivatives
/// at the nearer end (the robot holds the end state), never an extrapolation of the end piece.
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticSpline {
    /// `n + 10` knots: `t_0` six-fold, `t_1 .. t_(n-2)`, `t_(n-1)` six-fold.
    knots: Vec<f64>,
    /// Control points `d_j` (Eq. 18), row-major `(n + 4) x columns`.
    coeffs: Vec<f64>,
    columns: usize,
}

/// Fit the quintic B-spline through `(t_i, q_i)` with the end velocities and accelerations of
/// Eq. 22, column by column (the same result as scipy's `make_interp_spline(k=5, ...)`), and
/// refuse it if its derivatives overflow float64 ([`QuinticSpline::check_finite_derivatives`]).
///
/// * `t`: the `n >= 2` times, strictly increasing, finite.
/// * `q`: row-major `n x p` values (one column per joint).
/// * `v0`, `a0`, `v1`, `a1`: length `p` each, the first and second derivatives at `t_0` and
///   `t_(n-1)` (zeros for a start and stop at rest).
pub fn fit_quintic(t: &[f64], q: &[f64], v0: &[f64], a0: &[f64], v1: &[f64], a1: &[f64]) -> Result<QuinticSpline> {
    let spline = fit_quintic_unchecked(t, q, v0, a0, v1, a1)?;
    spline.check_finite_derivatives()?;
    Ok(spline)
}

/// [`fit_quintic`] without the derivative check: the planner's fits, through data inside the
/// numeric envelope, whose every evaluated value the certificate checks anyway (a non-finite
/// one is an error there). The check would cost half a fit again on long paths.
pub(crate) fn fit_quintic_unchecked(
    t: &[f64],
    q: &[f64],
    v0: &[f64],
    a0: &[f64],
    v1: &[f64],
    a1: &[f64],
) -> Result<QuinticSpline> {
    let n = t.len();
    let p = v0.len();
    validate(t, q, p, &[("v0", v0), ("a0", a0), ("v1", v1), ("a1", a1)])?;
    let knots = knot_vector(t);
    let nt = n + 4;
    let m = nt - 1;

    // The collocation matrix in scipy's row order (see the module docs).
    let mut band = BandMatrix::<KL, KU>::zeros(nt);
    // Rows 0 and 1: q'(t_0) = d^(1)_1 and q''(t_0) = d^(2)_2 (Eq. 22, expanded by Eq. 21).
    for r in 1..=2 {
        let w = eq21_weights(&knots, r, r);
        for (c, &wc) in w.iter().enumerate().take(r + 1) {
            band.set(r - 1, c, wc)?;
        }
    }
    // Row 2: q(t_0) = d_0, the only basis function that is non-zero at a (k+1)-fold end knot.
    band.set(2, 0, 1.0)?;
    // Rows 2 + i: q(t_i) = sum_j d_j N_(j,k)(t_i) (Eq. 18), on the span l = k + i that starts at
    // t_i (scipy's choice); N_(l,k)(t_l) = 0, so the row has five entries, columns i .. i + 4.
    let recips = KnotRecips::new(&knots);
    for i in 1..n - 1 {
        for (c, &b) in basis_at_knot(&knots, &recips, K + i).iter().enumerate() {
            band.set(2 + i, i + c, b)?;
        }
    }
    drop(recips); // 5 (n + 10) floats, not kept through the factorisation
    // Row n + 1: q(t_(n-1)) = d_m.
    band.set(n + 1, m, 1.0)?;
    // Rows n + 2 and n + 3: q'(t_(n-1)) = d^(1)_m and q''(t_(n-1)) = d^(2)_m (Eqs. 21-22).
    for r in 1..=2 {
        let w = eq21_weights(&knots, m, r);
        for (c, &wc) in w.iter().enumerate().take(r + 1) {
            band.set(n + 1 + r, m - r + c, wc)?;
        }
    }
    let lu = band.factor().map_err(|e| {
        PlanError::invalid(format!(
            "the quintic collocation matrix is singular (time steps too small or too uneven): {}",
            e.message()
        ))
    })?;

    // Right-hand sides in the same row order, row-major (n + 4) x p: solved in place, they
    // become the control points in the layout the spline keeps.
    let mut coeffs = Vec::with_capacity(nt * p);
    coeffs.extend_from_slice(v0);
    coeffs.extend_from_slice(a0);
    coeffs.extend_from_slice(q);
    coeffs.extend_from_slice(v1);
    coeffs.extend_from_slice(a1);
    lu.solve_rows_in_place(&mut coeffs, p)?;
    if let Some(at) = coeffs.iter().position(|d| !d.is_finite()) {
        let (j, c) = (at / p, at % p);
        return Err(PlanError::invalid_at(
            c,
            format!(
                "the quintic fit of column {c} overflowed (control point {j} = {}): time steps too small or too uneven",
                coeffs[at]
            ),
        ));
    }
    Ok(QuinticSpline { knots, coeffs, columns: p })
}

/// The planner's fit of the joints: zero end velocities and accelerations (start and stop at
/// rest), without the derivative check of [`fit_quintic`] (see [`fit_quintic_unchecked`]).
pub fn fit_quintic_at_rest(t: &[f64], q: &[f64], columns: usize) -> Result<QuinticSpline> {
    let zeros = vec![0.0; columns];
    fit_quintic_unchecked(t, q, &zeros, &zeros, &zeros, &zeros)
}

/// The input checks of [`fit_quintic`]: sizes, finiteness, strictly increasing times.
fn validate(t: &[f64], q: &[f64], p: usize, ends: &[(&str, &[f64])]) -> Result<()> {
    let n = t.len();
    // scipy needs n >= 2 as well (with n = 1 it fails building the collocation matrix).
    if n < 2 {
        return Err(PlanError::invalid(format!(
            "a quintic B-spline fit needs at least 2 points, got {n}"
        )));
    }
    for &(name, v) in ends {
        if v.len() != p {
            return Err(PlanError::invalid(format!(
                "v0, a0, v1, a1 must have one entry per column: v0 has {p}, {name} has {}",
                v.len()
            )));
        }
    }
    if n.checked_mul(p) != Some(q.len()) {
        return Err(PlanError::invalid(format!(
            "q must be row-major {n} x {p}, got len {}",
            q.len()
        )));
    }
    for (i, &ti) in t.iter().enumerate() {
        if !ti.is_finite() {
            return Err(PlanError::invalid_at(i, format!("t[{i}] is not finite: {ti}")));
        }
        if i > 0 && ti <= t[i - 1] {
            return Err(PlanError::invalid_at(
                i,
                format!(
                    "times must be strictly increasing: t[{}] = {}, t[{i}] = {ti}",
                    i - 1,
                    t[i - 1]
                ),
            ));
        }
    }
    // q is non-empty only when p > 0 (its length is n p), so the divisions are safe.
    if let Some(idx) = q.iter().position(|v| !v.is_finite()) {
        let (i, c) = (idx / p, idx % p);
        return Err(PlanError::invalid_at(i, format!("q[{i}][{c}] is not finite: {}", q[idx])));
    }
    for &(name, v) in ends {
        if let Some(c) = v.iter().position(|x| !x.is_finite()) {
            return Err(PlanError::invalid_at(c, format!("{name}[{c}] is not finite: {}", v[c])));
        }
    }
    Ok(())
}

/// scipy's `_augknt(t, 5)`: `t_0` and `t_(n-1)` six-fold around the interior times — the
/// paper's normalised knots `u_i` (defined after Eq. 17) times the duration, plus `t_0`.
fn knot_vector(t: &[f64]) -> Vec<f64> {
    let (first, last) = (t[0], t[t.len() - 1]);
    let mut knots = Vec::with_capacity(t.len() + 2 * K);
    knots.extend(std::iter::repeat_n(first, K));
    knots.extend_from_slice(t);
    knots.extend(std::iter::repeat_n(last, K));
    knots
}

/// The weights of `d_(j-r) .. d_j` in the derivative control point `d^(r)_j`, `r <= 2`, by the
/// recursion of Eq. 21: `d^(l)_i = (k-l+1) (d^(l-1)_i - d^(l-1)_(i-1)) / (u_(i+k-l+1) - u_i)`.
fn eq21_weights(knots: &[f64], j: usize, r: usize) -> [f64; 3] {
    // w[i]: the weights of d_(j-r) .. d_j in d^(l)_(j-r+i); level l = 0 is the identity.
    let mut w = [[0.0; 3]; 3];
    for (i, wi) in w.iter_mut().enumerate().take(r + 1) {
        wi[i] = 1.0;
    }
    for l in 1..=r {
        // Descending, so that w[i - 1] still holds level l - 1 when w[i] is updated.
        for i in (l..=r).rev() {
            let ji = j - r + i;
            let f = (K - l + 1) as f64 / (knots[ji + K - l + 1] - knots[ji]);
            let (lower, upper) = w.split_at_mut(i);
            for (a, &b) in upper[0].iter_mut().zip(&lower[i - 1]).take(r + 1) {
                *a = f * (*a - b);
            }
        }
    }
    w[r]
}

/// The reciprocal knot differences `1 / (t_(a+w) - t_a)` for the widths `w = 1..5` (zero where
/// the difference is zero: such entries are never used on a real span).
///
/// Why: the basis functions at the knots (the collocation rows) need 11 divisions each, in a
/// chain five levels deep; as reciprocals computed in one independent pass over the knots they
/// cost 5 divisions per point and leave the chain with multiplications only (measured on the
/// 686-point rows: 41 -> 33 µs; the in-place update of [`basis_at_knot`] then took it to 11 µs).
struct KnotRecips {
    len: usize,
    inv: Vec<f64>,
}

impl KnotRecips {
    fn new(knots: &[f64]) -> Self {
        let len = knots.len();
        let mut inv = vec![0.0; K * len];
        for w in 1..=K {
            let row = &mut inv[(w - 1) * len..w * len];
            for ((v, &hi), &lo) in row.iter_mut().zip(&knots[w..]).zip(knots) {
                let d = hi - lo;
                *v = if d > 0.0 { 1.0 / d } else { 0.0 };
            }
        }
        KnotRecips { len, inv }
    }

    /// `1 / (t_(a+w) - t_a)`.
    #[inline(always)]
    fn get(&self, w: usize, a: usize) -> f64 {
        self.inv[(w - 1) * self.len + a]
    }
}

/// The non-zero degree-5 basis functions at the knot `x = t_l`, on span `l`: `N_(l-5+c, 5)(t_l)`
/// for `c = 0..5` (`N_(l,5)(t_l) = 0` is left out).
///
/// This is the Cox–de Boor recursion (Eqs. 16-17) in the form and operation order of scipy's
/// `_deBoor_D` — degree `j` from degree `j - 1` by `w = N_(., j-1) / (t_(l+m) - t_(l+m-j))`,
/// `N_(l-j+m-1, j) += w (t_(l+m) - x)`, `N_(l-j+m, j) = w (x - t_(l+m-j))` — except that the
/// division is a multiplication by the precomputed reciprocal (so an entry may differ from
/// scipy's in the last bit). At `x = t_l` the last function of every degree `j >= 1` is an
/// exact zero (its factor `x - t_l` vanishes), so the `m = j` terms add exact zeros and are
/// skipped.
fn basis_at_knot(knots: &[f64], recips: &KnotRecips, l: usize) -> [f64; K] {
    let x = knots[l];
    // In place, one degree after the other, with the running `saved` term (as in Piegl and
    // Tiller's A2.2; the same operations as scipy's, without copying the previous degree).
    let mut nb = [0.0; K];
    // Degree 1: N_(l-1,1)(t_l) = (t_(l+1) - x) / (t_(l+1) - t_l), N_(l,1)(t_l) = 0.
    nb[0] = recips.get(1, l) * (knots[l + 1] - x);
    for j in 2..=K {
        let mut saved = 0.0;
        for r in 0..j - 1 {
            // scipy's term m = r + 1: w = N / (t_(l+m) - t_(l+m-j)).
            let w = nb[r] * recips.get(j, l + r + 1 - j);
            nb[r] = saved + w * (knots[l + r + 1] - x);
            saved = w * (x - knots[l + r + 1 - j]);
        }
        nb[j - 1] = saved;
    }
    nb
}

/// The Cox–de Boor triangle (Eqs. 16-17) at `x` on span `l` (`knots[l] <= x <= knots[l+1]`),
/// with the reciprocal knot differences `inv[j][m] = 1 / (t_(l+m) - t_(l+m-j))` of the span
/// precomputed: `tri[d][i] = N_(l-d+i, d)(x)`. Every such knot difference spans
/// `[knots[l], knots[l+1]]` and so is positive: the 0/0 of Eq. 17 never arises on a real span.
#[inline(always)]
fn cox_de_boor(knots: &[f64], l: usize, x: f64, inv: &Table) -> Table {
    let u = span_knots(knots, l);
    let mut right = [0.0; ORDER];
    let mut left = [0.0; ORDER];
    for m in 1..=K {
        right[m] = u[K - 1 + m] - x; // t_(l+m) - x
        left[m] = x - u[K - m]; // x - t_(l+1-m)
    }
    // One running row updated in place with the `saved` term (Piegl and Tiller's A2.2), each
    // value also written to its table row. Why not `tri[j] = nb` after each degree: the wide
    // loads of that copy cannot forward from the narrow stores just made, and that stall was
    // measured to dominate evaluation.
    let mut tri = [[0.0; ORDER]; ORDER];
    let mut nb = [0.0; ORDER];
    nb[0] = 1.0;
    tri[0][0] = 1.0;
    for j in 1..=K {
        let mut saved = 0.0;
        for r in 0..j {
            // scipy's term m = r + 1: w = N / (t_(l+m) - t_(l+m-j)).
            let w = nb[r] * inv[j][r + 1];
            let v = saved + w * right[r + 1];
            nb[r] = v;
            tri[j][r] = v;
            saved = w * left[j - r];
        }
        nb[j] = saved;
        tri[j][j] = saved;
    }
    tri
}

/// The knot-dependent constants of one span: the reciprocal knot differences of the triangle
/// and the factors `(k - r + 1) / (u_(j+k-r+1) - u_j)` of Eq. 21.
struct SpanConsts {
    /// The span's knot index `l = s + k`.
    l: usize,
    /// `tri_inv[j][m] = 1 / (t_(l+m) - t_(l+m-j))`, `1 <= m <= j <= k`.
    tri_inv: Table,
    /// `dfac[r][i]`: the Eq. 21 factor of `d^(r)_(l-k+r+i)`, `1 <= r <= max_deriv`.
    dfac: Table,
    max_deriv: usize,
}

impl SpanConsts {
    fn new(knots: &[f64], s: usize, max_deriv: usize) -> Self {
        let mut c = SpanConsts { l: 0, tri_inv: [[0.0; ORDER]; ORDER], dfac: [[0.0; ORDER]; ORDER], max_deriv };
        c.load(knots, s);
        c
    }

    /// Refill the constants for span `s`, in place: a span change in an evaluation loop then
    /// writes the tables once instead of building them and copying them over.
    #[inline]
    fn load(&mut self, knots: &[f64], s: usize) {
        let l = s + K;
        self.l = l;
        let u = span_knots(knots, l);
        for j in 1..=K {
            for m in 1..=j {
                self.tri_inv[j][m] = 1.0 / (u[K - 1 + m] - u[K - 1 + m - j]); // t_(l+m) - t_(l+m-j)
            }
        }
        eq21_factors(knots, l, self.max_deriv, &mut self.dfac);
    }

    /// [`Self::load`] of the next span: its knot window is this one's moved on by one knot, so
    /// every entry but the last of each row is the next entry of the row now, and only those of
    /// the new knot are divided out (10 divisions instead of 30; the same operands, so the same
    /// values to the bit). Sorted times (the breakpoints above all) step span by span.
    #[inline]
    fn advance(&mut self, knots: &[f64]) {
        let l = self.l + 1;
        self.l = l;
        let u = span_knots(knots, l);
        for j in 1..=K {
            for m in 1..j {
                self.tri_inv[j][m] = self.tri_inv[j][m + 1];
            }
            self.tri_inv[j][j] = 1.0 / (u[K - 1 + j] - u[K - 1]); // t_(l+j) - t_l
        }
        for r in 1..=K {
            if r > self.max_deriv {
                break;
            }
            for i in 0..K - r {
                self.dfac[r][i] = self.dfac[r][i + 1];
            }
            let i = K - r;
            self.dfac[r][i] = (K - r + 1) as f64 / (u[K + i] - u[r + i - 1]); // as eq21_factors
        }
    }

    /// The triangle at `x` (clamped into the span by the caller).
    fn triangle(&self, knots: &[f64], x: f64) -> Table {
        cox_de_boor(knots, self.l, x, &self.tri_inv)
    }

    /// The derivative control points of Eq. 21 for one column, levels `0..=max_deriv`, from the
    /// six control points `d_(l-k) .. d_l` of the span, into `dcp`.
    #[inline]
    fn derivative_control_points(&self, d: [f64; ORDER], dcp: &mut Table) {
        derivative_control_points(&self.dfac, d, self.max_deriv, dcp);
    }
}

/// Eq. 21 from the factors `f` of [`eq21_factors`]: `dcp[r][i] = d^(r)_(l-k+r+i)`, levels
/// `0..=max_deriv`, from the six control points `d_(l-k) .. d_l` of one column.
#[inline]
fn derivative_control_points(f: &Table, d: [f64; ORDER], max_deriv: usize, dcp: &mut Table) {
    dcp[0] = d;
    // Loops of fixed length (the levels up to K, stopped at max_deriv): unrolled.
    for r in 1..=K {
        if r > max_deriv {
            break;
        }
        for i in 0..ORDER - r {
            dcp[r][i] = f[r][i] * (dcp[r - 1][i + 1] - dcp[r - 1][i]);
        }
    }
}

/// The factors `(k - r + 1) / (u_(j+k-r+1) - u_j)` of Eq. 21 on the span with knot index `l`,
/// into `f`: `f[r][i]` multiplies the difference that gives `d^(r)_(l-k+r+i)`,
/// `1 <= r <= max_deriv`.
#[inline]
fn eq21_factors(knots: &[f64], l: usize, max_deriv: usize, f: &mut Table) {
    let u = span_knots(knots, l);
    for r in 1..=K {
        if r > max_deriv {
            break;
        }
        for i in 0..ORDER - r {
            // d^(r)_j with j = l-k+r+i: denominator u_(j+k-r+1) - u_j (Eq. 21), here
            // t_(l+1+i) - t_(l-k+r+i).
            f[r][i] = (K - r + 1) as f64 / (u[K + i] - u[r + i - 1]);
        }
    }
}

/// The knots `t_(l+1-k) ..= t_(l+k)` that the span with knot index `l` uses (the triangle's and
/// Eq. 21's), as an array: fixed offsets into it need no bounds checks.
#[inline(always)]
fn span_knots(knots: &[f64], l: usize) -> &[f64; 2 * K] {
    knots[l + 1 - K..=l + K].try_into().expect("a span has k knots on either side")
}

/// Unit roundoff of f64.
const U: f64 = f64::EPSILON / 2.0;

/// The `r`-th derivative from the triangle and the derivative control points: Eq. 20,
/// `q^(r)(x) = sum_i d^(r)_(l-k+r+i) N_(l-k+r+i, k-r)(x)`.
#[inline(always)]
fn derivative(tri: &Table, dcp: &Table, r: usize) -> f64 {
    match r {
        0 => derivative_of::<0>(tri, dcp),
        1 => derivative_of::<1>(tri, dcp),
        2 => derivative_of::<2>(tri, dcp),
        3 => derivative_of::<3>(tri, dcp),
        4 => derivative_of::<4>(tri, dcp),
        _ => derivative_of::<5>(tri, dcp),
    }
}

/// [`derivative`] of the order `R`, a constant: a sum of fixed length.
#[inline(always)]
fn derivative_of<const R: usize>(tri: &Table, dcp: &Table) -> f64 {
    let mut v = 0.0;
    for i in 0..ORDER - R {
        v += dcp[R][i] * tri[K - R][i];
    }
    v
}

impl QuinticSpline {
    /// Rebuild a spline from its parts (e.g. after pickling): `knots` as [`Self::knots`] gives
    /// them (end knots six-fold, interior knots strictly increasing), `control_points` row-major
    /// `(knots.len() - 6) x columns`.
    pub fn from_parts(knots: Vec<f64>, control_points: Vec<f64>, columns: usize) -> Result<Self> {
        if knots.len() < 2 * ORDER {
            return Err(PlanError::invalid(format!(
                "a quintic B-spline needs at least {} knots, got {}",
                2 * ORDER,
                knots.len()
            )));
        }
        let nt = knots.len() - ORDER;
        if let Some(i) = knots.iter().position(|x| !x.is_finite()) {
            return Err(PlanError::invalid_at(i, format!("knot {i} is not finite: {}", knots[i])));
        }
        if knots[..K].iter().any(|&x| x != knots[K]) || knots[nt + 1..].iter().any(|&x| x != knots[nt]) {
            return Err(PlanError::invalid("the first and the last knot must each be repeated 6 times"));
        }
        if let Some(i) = (K + 1..=nt).find(|&i| knots[i] <= knots[i - 1]) {
            return Err(PlanError::invalid_at(
                i,
                format!("interior knots must be strictly increasing: knot {} = {}, knot {i} = {}", i - 1, knots[i - 1], knots[i]),
            ));
        }
        if nt.checked_mul(columns) != Some(control_points.len()) {
            return Err(PlanError::invalid(format!(
                "control points must be row-major {nt} x {columns}, got len {}",
                control_points.len()
            )));
        }
        if let Some(i) = control_points.iter().position(|x| !x.is_finite()) {
            return Err(PlanError::invalid_at(i, format!("control point entry {i} is not finite")));
        }
        Ok(QuinticSpline { knots, coeffs: control_points, columns })
    }

    /// Refuse a spline whose derivatives overflow float64 (values or end conditions near its
    /// range, or times a hair apart), so that no evaluation of it gives ±inf or NaN: every
    /// derivative control point `d^(r)_j` of Eq. 21, `r = 1..5`, computed with the operations the
    /// evaluation uses, is finite. The `r`-th derivative is a convex combination of them on every
    /// span (Eq. 20), so this bounds it everywhere, at `O(n p)` cost (no evaluation).
    pub fn check_finite_derivatives(&self) -> Result<()> {
        let (nt, p, t) = (self.n_control_points(), self.columns, &self.knots);
        // One pass over the control points, j ascending: `last[c][r - 1]` is d^(r-1)_(j-1) of
        // column c, so d^(r)_j = f_r(j) (d^(r-1)_j - d^(r-1)_(j-1)) with
        // f_r(j) = (k - r + 1) / (t_(j+k-r+1) - t_j) needs no copy of the control points. A
        // non-finite d^(r)_j makes d^(r+1)_j or d^(r+1)_(j+1) non-finite (f_r > 0), so it
        // reaches level 5: only d^(5)_j (defined from j = 5 on) is tested; the control points
        // themselves are finite.
        let mut last = vec![[0.0f64; K]; p];
        let mut finite = true;
        for j in 0..nt {
            // f[r - 1] = f_r(j), 0 where d^(r)_j is not defined (r > j).
            let f: [f64; K] = std::array::from_fn(|i| if i < j { (K - i) as f64 / (t[j + K - i] - t[j]) } else { 0.0 });
            for (l, &d0) in last.iter_mut().zip(&self.coeffs[j * p..(j + 1) * p]) {
                let d1 = f[0] * (d0 - l[0]);
                let d2 = f[1] * (d1 - l[1]);
                let d3 = f[2] * (d2 - l[2]);
                let d4 = f[3] * (d3 - l[3]);
                let d5 = f[4] * (d4 - l[4]);
                *l = [d0, d1, d2, d3, d4];
                finite &= j < K || d5.is_finite();
            }
            if !finite {
                return Err(PlanError::invalid(format!(
                    "the fitted spline's derivatives are not finite near t = {} s: the values or end conditions are too large for float64, or the times too close together",
                    t[j]
                )));
            }
        }
        Ok(())
    }

    /// The knot vector (`n + 10` entries, scipy's `BSpline.t`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The control points, row-major `(n + 4) x columns` (scipy's `BSpline.c`).
    pub fn control_points(&self) -> &[f64] {
        &self.coeffs
    }

    /// The number of columns (joints).
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// The number of control points, `n + 4`.
    pub fn n_control_points(&self) -> usize {
        self.knots.len() - ORDER
    }

    /// The number of polynomial pieces, `n - 1`.
    pub fn n_spans(&self) -> usize {
        self.breakpoints().len() - 1
    }

    /// The `n` breakpoints `t_0 .. t_(n-1)` (the fitted times); span `s` is
    /// `[breakpoints[s], breakpoints[s + 1]]`.
    pub fn breakpoints(&self) -> &[f64] {
        &self.knots[K..=self.n_control_points()]
    }

    /// The first time, `t_0`.
    pub fn t_start(&self) -> f64 {
        self.knots[0]
    }

    /// The last time, `t_(n-1)`.
    pub fn t_end(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// The `deriv`-th derivative (0..=5) of every column at time `t`, into `out` (len `columns`).
    /// Times outside `[t_0, t_(n-1)]` are clamped to it; NaN is an error.
    pub fn eval(&self, t: f64, deriv: usize, out: &mut [f64]) -> Result<()> {
        self.check_eval(1, deriv, out.len(), 1)?;
        if t.is_nan() {
            return Err(PlanError::invalid_at(0, "the evaluation time is NaN"));
        }
        let (s, x) = self.locate(t, None);
        let consts = SpanConsts::new(&self.knots, s, deriv);
        let tri = consts.triangle(&self.knots, x);
        for (c, o) in out.iter_mut().enumerate() {
            let mut dcp = [[0.0; ORDER]; ORDER];
            consts.derivative_control_points(self.span_control_points(s, c), &mut dcp);
            *o = derivative(&tri, &dcp, deriv);
        }
        Ok(())
    }

    /// The `deriv`-th derivative (0..=5) at every time in `times`, into `out`, row-major
    /// `times.len() x columns`. Sorted times take a fast path; any order is accepted. Times are
    /// clamped to `[t_0, t_(n-1)]`; a NaN is an error naming its index.
    pub fn eval_many(&self, times: &[f64], deriv: usize, out: &mut [f64]) -> Result<()> {
        self.check_eval(times.len(), deriv, out.len(), 1)?;
        self.eval_blocks(times, deriv, deriv, out)
    }

    /// All derivatives `0..=max_deriv` (`max_deriv <= 5`) at every time, sharing the span search
    /// and the basis functions: `out` holds `max_deriv + 1` blocks, each row-major
    /// `times.len() x columns` as [`Self::eval_many`] writes it (shape `(max_deriv+1, m, p)`).
    pub fn eval_many_derivs(&self, times: &[f64], max_deriv: usize, out: &mut [f64]) -> Result<()> {
        self.check_eval(times.len(), max_deriv, out.len(), max_deriv + 1)?;
        self.eval_blocks(times, 0, max_deriv, out)
    }

    /// Derivatives `lo..=hi` at every time into `hi - lo + 1` blocks of `out` (sizes checked by
    /// the caller). The span constants and derivative control points are recomputed only when
    /// the span changes, which for sorted times is once per span.
    fn eval_blocks(&self, times: &[f64], lo: usize, hi: usize, out: &mut [f64]) -> Result<()> {
        let p = self.columns;
        let block = times.len() * p;
        let mut dcp = vec![[[0.0; ORDER]; ORDER]; p];
        // The span whose constants are loaded; `consts` starts on span 0 but is not yet filled in.
        let mut loaded: Option<usize> = None;
        let mut consts = SpanConsts::new(&self.knots, 0, hi);
        for (i, &t) in times.iter().enumerate() {
            if t.is_nan() {
                return Err(PlanError::invalid_at(i, format!("evaluation time {i} is NaN")));
            }
            let (s, x) = self.locate(t, loaded);
            if loaded != Some(s) {
                match loaded {
                    Some(prev) if prev + 1 == s => consts.advance(&self.knots),
                    _ => consts.load(&self.knots, s),
                }
                for (col, d) in dcp.iter_mut().enumerate() {
                    consts.derivative_control_points(self.span_control_points(s, col), d);
                }
                loaded = Some(s);
            }
            let tri = consts.triangle(&self.knots, x);
            for r in lo..=hi {
                let at = (r - lo) * block + i * p;
                for (o, d) in out[at..at + p].iter_mut().zip(&dcp) {
                    *o = derivative(&tri, d, r);
                }
            }
        }
        Ok(())
    }

    /// A bound of the rounding of the float evaluation ([`Self::eval_many_derivs`]) of the
    /// derivatives `0..=max_deriv` of every column anywhere on `span`, into `out[c][r]` (units
    /// of the derivative: mm or rad per s^r). A running error analysis of the evaluation's
    /// steps: the derivative control points of Eq. 21, `d^(r)_i = f (d^(r-1)_i - d^(r-1)_(i-1))`,
    /// carry the errors of the level below times `|f|` plus `4u |d^(r)_i|` (the knot
    /// difference, the division, the difference and the product); the value is their convex
    /// combination by the basis of degree `k - r`, whose own rounding is below
    /// `(3 (k - r) + 4) u max |d^(r)_i|`. The control points are exact (they are the spline);
    /// every bound is doubled for the second-order terms. On a span of a millisecond it is
    /// ~1e-13 of the value; on one of a few microseconds a third derivative is a divided
    /// difference over gaps of 1e-6 s and its rounding reaches 1e-4 of it.
    ///
    /// First the a priori bound: every factor is at most `1 / g`, `g` the shortest knot gap
    /// the factors span, so `|d^(r)| <= (2 / g)^(r-1) max |d_i - d_(i-1)| / g` and the errors
    /// are at most `4u r` of that (by induction on the recursion below). Where it is at most
    /// `negligible[c][r]` for every column and order it is returned (still a bound, only
    /// looser, at one division per span); the recursion runs only where it is not (short or
    /// uneven spans, and the clamped ends).
    pub(crate) fn evaluation_rounding(
        &self,
        span: usize,
        max_deriv: usize,
        negligible: &[[f64; ORDER]],
        out: &mut [[f64; ORDER]],
    ) {
        debug_assert!(span < self.n_spans() && max_deriv <= K);
        debug_assert!(negligible.len() == self.columns && out.len() == self.columns);
        let l = span + K;
        // The factors of levels 1..=k use the knots u_(l-k+1) ..= u_(l+k).
        let u = span_knots(&self.knots, l);
        let g = (0..2 * K - 1).fold(f64::INFINITY, |a, i| a.min(u[i + 1] - u[i]));
        if g > 0.0 {
            let inv = 2.0 / g;
            let mut coarse_ok = true;
            for (c, (o, neg)) in out.iter_mut().zip(negligible).enumerate() {
                let d = self.span_control_points(span, c);
                let d0 = d.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                // |d^(1)| <= max |d_i - d_(i-1)| / g: the differences, not the values, grow.
                let mut grow = (0..K).fold(0.0f64, |a, i| a.max((d[i + 1] - d[i]).abs())) / g;
                o[0] = 2.0 * (3 * K + 4) as f64 * U * d0;
                coarse_ok &= o[0] <= neg[0];
                // Fixed-length levels, stopped at max_deriv: unrolled.
                for r in 1..=K {
                    if r > max_deriv {
                        break;
                    }
                    if r > 1 {
                        grow *= inv;
                    }
                    o[r] = 2.0 * (4 * r + 3 * (K - r) + 4) as f64 * U * grow;
                    coarse_ok &= o[r] <= neg[r];
                }
            }
            if coarse_ok {
                return;
            }
        }
        let mut f = [[0.0; ORDER]; ORDER];
        eq21_factors(&self.knots, l, max_deriv, &mut f);
        for (c, o) in out.iter_mut().enumerate() {
            // e[r][i]: the bound of the error of d[r][i], computed as the evaluation computes it.
            let mut d = [[0.0; ORDER]; ORDER];
            derivative_control_points(&f, self.span_control_points(span, c), max_deriv, &mut d);
            let mut e = [[0.0; ORDER]; ORDER];
            for r in 0..=max_deriv {
                if r > 0 {
                    for i in 0..ORDER - r {
                        e[r][i] = f[r][i].abs() * (e[r - 1][i + 1] + e[r - 1][i]) + 4.0 * U * d[r][i].abs();
                    }
                }
                let (dmax, emax) =
                    (0..ORDER - r).fold((0.0f64, 0.0f64), |(a, b), i| (a.max(d[r][i].abs()), b.max(e[r][i])));
                o[r] = 2.0 * (emax + (3 * (K - r) + 4) as f64 * U * dmax);
            }
        }
    }

    /// The monomial coefficients `c_0 .. c_5` of column `column` on span `span`, in local time
    /// `tau = t - breakpoints[span]`: `q(t) = sum_r c_r tau^r` on `[t_span, t_(span+1)]`.
    /// Exact up to rounding: `c_r = q^(r)(t_span+) / r!`, the right-hand derivatives at the span
    /// start (Eq. 20 on the span).
    pub fn span_polynomial(&self, span: usize, column: usize) -> Result<[f64; ORDER]> {
        if column >= self.columns {
            return Err(PlanError::invalid_at(
                column,
                format!("column {column} out of range: the spline has {} columns", self.columns),
            ));
        }
        let (consts, tri) = self.span_start(span)?;
        Ok(self.monomial(span, column, &consts, &tri))
    }

    /// [`Self::span_polynomial`] for every column at once, into `out` (len `columns`).
    pub fn span_polynomials(&self, span: usize, out: &mut [[f64; ORDER]]) -> Result<()> {
        if out.len() != self.columns {
            return Err(PlanError::invalid(format!(
                "output must have one entry per column ({}), got {}",
                self.columns,
                out.len()
            )));
        }
        let (consts, tri) = self.span_start(span)?;
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.monomial(span, c, &consts, &tri);
        }
        Ok(())
    }

    /// The span constants (all derivative orders) and the triangle at the start of `span`.
    fn span_start(&self, span: usize) -> Result<(SpanConsts, Table)> {
        if span >= self.n_spans() {
            return Err(PlanError::invalid_at(
                span,
                format!("span {span} out of range: the spline has {} spans", self.n_spans()),
            ));
        }
        let consts = SpanConsts::new(&self.knots, span, K);
        let tri = consts.triangle(&self.knots, self.knots[span + K]);
        Ok((consts, tri))
    }

    /// `c_r = q^(r)(t_s) / r!` for one column.
    fn monomial(&self, s: usize, column: usize, consts: &SpanConsts, tri: &Table) -> [f64; ORDER] {
        let mut dcp = [[0.0; ORDER]; ORDER];
        consts.derivative_control_points(self.span_control_points(s, column), &mut dcp);
        let mut c = [0.0; ORDER];
        let mut fact = 1.0;
        for (r, cr) in c.iter_mut().enumerate() {
            if r > 0 {
                fact *= r as f64;
            }
            *cr = derivative(tri, &dcp, r) / fact;
        }
        c
    }

    /// The six control points `d_s .. d_(s+5)` of column `c` that act on span `s`.
    fn span_control_points(&self, s: usize, c: usize) -> [f64; ORDER] {
        let p = self.columns;
        std::array::from_fn(|j| self.coeffs[(s + j) * p + c])
    }

    fn check_eval(&self, n_times: usize, deriv: usize, out_len: usize, blocks: usize) -> Result<()> {
        if deriv > K {
            return Err(PlanError::invalid(format!(
                "derivative order {deriv} out of range 0..={K}"
            )));
        }
        let need = n_times.checked_mul(self.columns).and_then(|v| v.checked_mul(blocks));
        if need != Some(out_len) {
            return Err(PlanError::invalid(format!(
                "output buffer has length {out_len}, need {blocks} x {n_times} x {}",
                self.columns
            )));
        }
        Ok(())
    }

    /// The span `s` holding `t` (half-open `[b_s, b_(s+1))`, the last span closed) and `t`
    /// clamped to `[t_0, t_(n-1)]`. `hint`, the previous span, makes sorted times O(1).
    fn locate(&self, t: f64, hint: Option<usize>) -> (usize, f64) {
        let b = self.breakpoints();
        let last = b.len() - 2;
        let x = t.clamp(b[0], b[last + 1]);
        let fits = |s: usize| b[s] <= x && (s == last || x < b[s + 1]);
        if let Some(h) = hint {
            if fits(h) {
                return (h, x);
            }
            if h < last && fits(h + 1) {
                return (h + 1, x);
            }
        }
        // The number of interior breakpoints <= x is the span index.
        (b[1..=last].partition_point(|&v| v <= x), x)
    }
}

#[cfg(test)]
mod tests;
