//! Banded LU factorisation with partial pivoting, in LAPACK's band storage: the same algorithm
//! as LAPACK's `dgbtf2` / `dgbtrs`, which scipy's `make_interp_spline` reaches through `gbsv`
//! (for a band this narrow `dgbtrf` falls back to the unblocked `dgbtf2`). faer has no banded
//! solver, so this is it, written on faer's matrices: the band lives in a `faer::Mat` and the
//! right-hand sides are a `faer::MatMut`.
//!
//! Why not a dense or general sparse LU: the quintic collocation matrix of stage 5 has only five
//! diagonals and `n` can be 10^6; the factorisation here costs O(n kl (kl + ku)) time and
//! O(n (2 kl + ku + 1)) memory, with the same row interchanges as LAPACK.

use crate::error::{PlanError, Result};
use faer::prelude::{Reborrow, ReborrowMut};
use faer::{MatMut, MatRef};

/// A square band matrix of order `n` with `KL` sub- and `KU` super-diagonals.
///
/// Storage is LAPACK's layout for `?gbtrf`: `2 KL + KU + 1` rows by `n` columns, column-major,
/// with `A[i][j]` at row `KL + KU + i - j` of column `j`. The top `KL` rows start out zero and
/// receive the fill-in of `U`, whose upper bandwidth grows to `KL + KU` through the row
/// interchanges. The bandwidths are constants so that the short inner loops unroll.
#[derive(Debug, Clone)]
pub struct BandMatrix<const KL: usize, const KU: usize> {
    ab: Vec<f64>,
    n: usize,
}

impl<const KL: usize, const KU: usize> BandMatrix<KL, KU> {
    /// Rows of the band storage (LAPACK's `LDAB`).
    pub const LDAB: usize = 2 * KL + KU + 1;
    /// The storage row of the diagonal (`KL + KU`, LAPACK's `KV`).
    const KV: usize = KL + KU;

    /// The zero matrix of order `n`.
    pub fn zeros(n: usize) -> Self {
        BandMatrix { ab: vec![0.0; Self::LDAB * n], n }
    }

    /// The order of the matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// The band storage as a faer view (`LDAB x n`, LAPACK layout).
    pub fn band(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.ab, Self::LDAB, self.n)
    }

    /// Set `A[i][j] = value`; an element outside the band (or the matrix) is an internal error,
    /// since the caller's sparsity pattern is then not what it claims.
    pub fn set(&mut self, i: usize, j: usize, value: f64) -> Result<()> {
        let at = self.position(i, j).ok_or_else(|| {
            PlanError::internal(format!(
                "band matrix element ({i}, {j}) is outside the band (n = {}, kl = {KL}, ku = {KU})",
                self.n
            ))
        })?;
        self.ab[at] = value;
        Ok(())
    }

    /// `A[i][j]`, zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.position(i, j).map_or(0.0, |at| self.ab[at])
    }

    /// The storage index of `A[i][j]` when it lies within the band.
    fn position(&self, i: usize, j: usize) -> Option<usize> {
        (i < self.n && j < self.n && j <= i + KU && i <= j + KL)
            .then(|| j * Self::LDAB + Self::KV + i - j)
    }

    /// Factor `P A = L U` by Gaussian elimination with partial pivoting (LAPACK `dgbtf2`).
    ///
    /// LAPACK carries on past a zero pivot and reports it in `info`; scipy then raises
    /// `LinAlgError("Colocation matrix is singular.")`. Here a zero (or non-finite) pivot stops
    /// at once with an error naming the column.
    pub fn factor(self) -> Result<BandLu<KL, KU>> {
        let BandMatrix { mut ab, n } = self;
        let (ld, kv) = (Self::LDAB, Self::KV);
        let mut piv = vec![0usize; n];
        // `ju`: the last column that the rows eliminated so far reach (fill-in included).
        let mut ju = 0usize;
        for j in 0..n {
            let km = KL.min(n - 1 - j);
            // The pivot: the first entry of largest magnitude on or below the diagonal (`idamax`).
            let col = &ab[j * ld + kv..j * ld + kv + km + 1];
            let (mut jp, mut amax) = (0usize, col[0].abs());
            for (r, a) in col.iter().enumerate().skip(1) {
                if a.abs() > amax {
                    jp = r;
                    amax = a.abs();
                }
            }
            if !(amax > 0.0 && amax.is_finite()) {
                return Err(PlanError::invalid_at(
                    j,
                    format!("the banded system is singular (pivot {amax} in column {j})"),
                ));
            }
            piv[j] = j + jp;
            ju = ju.max((j + KU + jp).min(n - 1));
            if jp != 0 {
                // Interchange rows j and j + jp over columns j..=ju.
                for jj in j..=ju {
                    ab.swap(jj * ld + kv + j - jj, jj * ld + kv + j + jp - jj);
                }
            }
            if km > 0 {
                // Multipliers: column j below the diagonal times the reciprocal of the pivot
                // (LAPACK scales by the reciprocal, and so do we, to take the same rounding).
                let mut mult = [0.0; KL];
                let col = &mut ab[j * ld + kv..j * ld + kv + km + 1];
                let rpiv = 1.0 / col[0];
                for (m, c) in mult.iter_mut().zip(&mut col[1..]) {
                    *c *= rpiv;
                    *m = *c;
                }
                // Rank-1 update of the trailing block (`dger`, which skips zero pivot-row entries).
                for jj in j + 1..=ju {
                    let top = jj * ld + kv + j - jj;
                    let c = &mut ab[top..=top + km];
                    let u = c[0];
                    if u != 0.0 {
                        for (cr, &m) in c[1..].iter_mut().zip(&mult[..km]) {
                            *cr -= m * u;
                        }
                    }
                }
            }
        }
        Ok(BandLu { ab, piv, n })
    }
}

/// The factors of a [`BandMatrix`]: `L` (unit lower, multipliers below the diagonal) and `U`
/// (upper bandwidth `KL + KU`) in band storage, plus the row interchanges, as `dgbtrf` leaves
/// them.
#[derive(Debug, Clone)]
pub struct BandLu<const KL: usize, const KU: usize> {
    ab: Vec<f64>,
    piv: Vec<usize>,
    n: usize,
}

impl<const KL: usize, const KU: usize> BandLu<KL, KU> {
    const LDAB: usize = BandMatrix::<KL, KU>::LDAB;
    const KV: usize = KL + KU;

    /// The order of the factored matrix.
    pub fn order(&self) -> usize {
        self.n
    }

    /// The factors in LAPACK band storage, as a faer view (`LDAB x n`).
    pub fn band(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.ab, Self::LDAB, self.n)
    }

    /// Solve `A X = B` in place for a faer view of right-hand sides of any layout (copied
    /// through a row-major scratch buffer for [`Self::solve_rows_in_place`]).
    pub fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) -> Result<()> {
        let (nr, nc) = (rhs.nrows(), rhs.ncols());
        if nr != self.n {
            return Err(PlanError::internal(format!(
                "right-hand side has {nr} rows, the banded matrix is of order {}",
                self.n
            )));
        }
        let mut rows = Vec::with_capacity(nr * nc);
        for i in 0..nr {
            rows.extend(rhs.rb().row(i).iter().copied());
        }
        self.solve_rows_in_place(&mut rows, nc)?;
        for (i, row) in rows.chunks_exact(nc.max(1)).enumerate().take(nr) {
            for (dst, &src) in rhs.rb_mut().row_mut(i).iter_mut().zip(row) {
                *dst = src;
            }
        }
        Ok(())
    }

    /// Solve `A X = B` in place, `b` row-major `n x ncols` (LAPACK `dgbtrs`, no transpose:
    /// apply `P` and `L^-1`, then back-substitute with the banded `U` as `dtbsv` does).
    ///
    /// Columns advance together, four at a time, row by row: each column's substitution is a
    /// serial chain (a division per row), so interleaving columns overlaps their latencies, and
    /// the fixed width lets the compiler unroll and vectorise. Per element the operations and
    /// their order are LAPACK's, so the rounding is the same. (LAPACK skips updates by an exact
    /// zero; that changes nothing but the sign of a zero, so we do not.)
    pub fn solve_rows_in_place(&self, b: &mut [f64], ncols: usize) -> Result<()> {
        if b.len() != self.n * ncols {
            return Err(PlanError::internal(format!(
                "right-hand sides have {} entries, need {} x {ncols}",
                b.len(),
                self.n
            )));
        }
        let mut c0 = 0;
        while c0 + 4 <= ncols {
            self.solve_block::<4>(b, ncols, c0);
            c0 += 4;
        }
        while c0 < ncols {
            self.solve_block::<1>(b, ncols, c0);
            c0 += 1;
        }
        Ok(())
    }

    /// [`Self::solve_rows_in_place`] for the `W` columns `c0 .. c0 + W` of row-major `b` with
    /// `p` columns (sizes checked by the caller).
    fn solve_block<const W: usize>(&self, b: &mut [f64], p: usize, c0: usize) {
        let (n, ld, kv) = (self.n, Self::LDAB, Self::KV);
        let load = |b: &[f64], r: usize| -> [f64; W] {
            let row = &b[r * p + c0..r * p + c0 + W];
            std::array::from_fn(|c| row[c])
        };
        let store = |b: &mut [f64], r: usize, v: [f64; W]| {
            b[r * p + c0..r * p + c0 + W].copy_from_slice(&v);
        };
        for j in 0..n.saturating_sub(1) {
            let lm = KL.min(n - 1 - j);
            let l = self.piv[j];
            let mut y = load(b, j);
            if l != j {
                let yl = load(b, l);
                store(b, l, y);
                y = yl;
                store(b, j, y);
            }
            let mult = &self.ab[j * ld + kv + 1..=j * ld + kv + lm];
            for (r, &m) in mult.iter().enumerate() {
                let mut x = load(b, j + 1 + r);
                for (xc, &yc) in x.iter_mut().zip(&y) {
                    *xc -= m * yc;
                }
                store(b, j + 1 + r, x);
            }
        }
        for j in (0..n).rev() {
            // Column j of U: rows j - m .. j at storage rows kv - m .. kv.
            let m = kv.min(j);
            let col = &self.ab[j * ld + kv - m..=j * ld + kv];
            let mut y = load(b, j);
            for yc in y.iter_mut() {
                *yc /= col[m];
            }
            store(b, j, y);
            for (r, &u) in col[..m].iter().enumerate().rev() {
                let mut x = load(b, j - m + r);
                for (xc, &yc) in x.iter_mut().zip(&y) {
                    *xc -= yc * u;
                }
                store(b, j - m + r, x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::Solve;
    use faer::Mat;

    /// A small deterministic generator (splitmix64) so the tests need no extra crate.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Random band matrices with small diagonals (so that pivoting really happens) against
    /// faer's dense LU with partial pivoting.
    fn check_against_dense<const KL: usize, const KU: usize>(n: usize, rng: &mut Rng) {
        let mut band = BandMatrix::<KL, KU>::zeros(n);
        let mut dense = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(KL)..(i + KU + 1).min(n) {
                let v = if i == j { 0.1 * rng.next() } else { rng.next() };
                band.set(i, j, v).unwrap();
                dense[(i, j)] = v;
            }
        }
        for i in 0..n {
            for j in 0..n {
                assert_eq!(band.get(i, j), dense[(i, j)]);
                if let Some(row) = (KL + KU + i).checked_sub(j).filter(|_| band.position(i, j).is_some()) {
                    assert_eq!(band.band()[(row, j)], dense[(i, j)]);
                }
            }
        }
        let nrhs = 6;
        let b = Mat::<f64>::from_fn(n, nrhs, |_, _| rng.next());
        let expected = dense.partial_piv_lu().solve(&b);
        let lu = band.factor().unwrap();
        assert_eq!((lu.order(), lu.band().nrows(), lu.band().ncols()), (n, 2 * KL + KU + 1, n));
        let mut x = b.clone();
        lu.solve_in_place(x.as_mut()).unwrap();
        // A transposed (row-stride) view and a flat row-major buffer must agree.
        let mut xt = b.transpose().to_owned();
        lu.solve_in_place(xt.as_mut().transpose_mut()).unwrap();
        let mut flat: Vec<f64> = (0..n).flat_map(|i| (0..nrhs).map(move |c| (i, c))).map(|(i, c)| b[(i, c)]).collect();
        lu.solve_rows_in_place(&mut flat, nrhs).unwrap();
        assert!(lu.solve_rows_in_place(&mut flat[1..], nrhs).is_err());
        for i in 0..n {
            for c in 0..nrhs {
                let scale = 1.0 + expected[(i, c)].abs();
                assert!((x[(i, c)] - expected[(i, c)]).abs() < 1e-9 * scale, "n={n} kl={KL} ku={KU}");
                assert_eq!(x[(i, c)], xt[(c, i)]);
                assert_eq!(x[(i, c)], flat[i * nrhs + c]);
            }
        }
        // The residual of the band solve itself.
        for c in 0..nrhs {
            for i in 0..n {
                let ax: f64 = (0..n).map(|j| dense[(i, j)] * x[(j, c)]).sum();
                assert!((ax - b[(i, c)]).abs() < 1e-9 * (1.0 + b[(i, c)].abs()));
            }
        }
    }

    #[test]
    fn banded_lu_matches_dense_lu() {
        let mut rng = Rng(7);
        check_against_dense::<0, 0>(1, &mut rng);
        check_against_dense::<1, 1>(2, &mut rng);
        check_against_dense::<2, 2>(5, &mut rng);
        check_against_dense::<2, 2>(40, &mut rng);
        check_against_dense::<3, 1>(9, &mut rng);
        check_against_dense::<1, 4>(12, &mut rng);
        check_against_dense::<5, 5>(30, &mut rng);
        check_against_dense::<5, 5>(3, &mut rng);
    }

    #[test]
    fn out_of_band_and_singular_are_errors() {
        let mut band = BandMatrix::<1, 1>::zeros(4);
        assert!(band.set(0, 2, 1.0).is_err());
        assert!(band.set(3, 1, 1.0).is_err());
        assert!(band.set(4, 4, 1.0).is_err());
        assert_eq!(band.get(0, 3), 0.0);
        // Column 1 entirely zero: singular.
        band.set(0, 0, 1.0).unwrap();
        band.set(2, 2, 1.0).unwrap();
        band.set(3, 3, 1.0).unwrap();
        let err = band.factor().unwrap_err();
        assert_eq!(err.index(), Some(1));
        let mut nan = BandMatrix::<1, 1>::zeros(2);
        nan.set(0, 0, f64::NAN).unwrap();
        nan.set(1, 1, 1.0).unwrap();
        assert!(nan.factor().is_err());
        let lu = BandMatrix::<1, 1>::zeros(0).factor().unwrap();
        assert!(lu.solve_in_place(Mat::<f64>::zeros(0, 2).as_mut()).is_ok());
        assert!(lu.solve_in_place(Mat::<f64>::zeros(1, 2).as_mut()).is_err());
    }
}
