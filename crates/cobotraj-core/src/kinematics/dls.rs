//! Numerical inverse kinematics of any chain: damped least squares (DLS) with adaptive damping,
//! joint ranges by projection, seeded so that a path stays on one branch.
//!
//! One iteration at `q` with task error `e` (position, mm; for a full pose also the rotation
//! vector of `R_target R^T` times the chain's characteristic length `L`, so that all rows are mm):
//! 1. `J` = the task rows of the geometric Jacobian (orientation rows also times `L`).
//! 2. Joints at a range bound whose step would push them out are frozen (their columns zeroed)
//!    and the step is recomputed, until no frozen joint is left to add (projected DLS).
//! 3. Step: `dq = J^T (J J^T + lambda^2 I)^-1 e` when the active joints are at least as many as
//!    the task rows (the minimal-norm step, for a redundant chain), else
//!    `dq = (J^T J + lambda^2 I)^-1 J^T e`. Damping (Nakamura & Hanafusa; Chiaverini):
//!    `lambda^2 = (1 - (sigma_min / eps)^2) lambda_max^2` when the smallest singular value of `J`
//!    is below `eps = DAMP_SIGMA_REL L`, else 0, so away from singularities it is Gauss-Newton;
//!    and even below it the undamped step is taken when it is small (at most [`MAX_STEP_RAD`] per
//!    joint), so that convergence near a singularity still ends quadratically.
//! 4. The step is capped at [`MAX_STEP_RAD`] per joint, clamped into the ranges, and halved
//!    until the error decreases (at most [`BACKTRACK_HALVINGS`] times; else the descent has
//!    stalled, and is restarted from a kicked pose at most [`STALL_RESTARTS`] times).
//! 5. On a redundant chain (a 7-joint arm's pose, a 6-joint arm's position) the converged
//!    solution is then moved in the null space towards the seed (the previous point's joints):
//!    `dq = z + J^T (J J^T)^-1 (e - J z)`, `z = q_seed - q` (undamped: a solution kept is
//!    away from singularities; none from a joint at a range bound), and the task re-converged
//!    from there by steps 1-4, for as long as that brings the joints nearer the seed (at most
//!    [`NULL_ROUNDS`] rounds). The solution is then where the distance
//!    to the seed is stationary on the pose's self-motion manifold, not wherever the minimal-norm
//!    steps drifted.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

use super::chain::{ChainState, Frame};
use super::{IkOptions, Robot, MAX_DOF};

/// Damping starts when `sigma_min(J) < DAMP_SIGMA_REL * L` (mm/rad, `L` = the chain's
/// characteristic length, the sum of its link lengths and offsets).
const DAMP_SIGMA_REL: f64 = 0.02;
/// The largest damping `lambda_max = DAMP_LAMBDA_REL * L` (mm/rad), reached at a singularity.
const DAMP_LAMBDA_REL: f64 = 0.02;
/// Largest joint step per iteration (rad): keeps Gauss-Newton from leaping across branches.
pub(crate) const MAX_STEP_RAD: f64 = 0.5;
/// Step halvings tried before an iteration is declared stalled.
const BACKTRACK_HALVINGS: usize = 12;
/// Restarts after a stall short of the target (each from the stalled pose, kicked).
const STALL_RESTARTS: usize = 2;
/// The kick of a restart, per joint (rad): small beside the joint ranges, large enough that the
/// second-order gain of bending out of a singular pose shows in one Gauss-Newton step.
const KICK_RAD: f64 = 0.1;
/// Rounds of null-space motion towards the seed after convergence (step 5).
const NULL_ROUNDS: usize = 4;

/// What the solver is asked to reach, in the world frame.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Target {
    Position(Vector3<f64>),
    Pose(Frame),
}

/// Outcome of one DLS solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    pub q: [f64; MAX_DOF],
    pub iterations: usize,
    pub residual_mm: f64,
    pub residual_rad: f64,
    pub converged: bool,
}

/// The solver's view of the robot: ranges as arrays, `±inf` when ranges are ignored.
pub(crate) struct Dls<'a> {
    robot: &'a Robot,
    lo: [f64; MAX_DOF],
    hi: [f64; MAX_DOF],
    l_char: f64,
    opts: &'a IkOptions,
}

impl<'a> Dls<'a> {
    pub(crate) fn new(robot: &'a Robot, opts: &'a IkOptions, respect_ranges: bool) -> Self {
        let mut lo = [f64::NEG_INFINITY; MAX_DOF];
        let mut hi = [f64::INFINITY; MAX_DOF];
        if respect_ranges {
            let lim = robot.limits();
            lo[..robot.dof()].copy_from_slice(&lim.range_lo);
            hi[..robot.dof()].copy_from_slice(&lim.range_hi);
        }
        Dls {
            robot,
            lo,
            hi,
            l_char: robot.characteristic_length_mm(),
            opts,
        }
    }

    /// Task error: `e` (mm, rows 3..6 zero for a position task), position and angle residuals.
    fn residual(&self, target: &Target, st: &ChainState) -> (Vector6<f64>, f64, f64) {
        match target {
            Target::Position(p) => {
                let e = p - st.tool.p;
                (Vector6::new(e.x, e.y, e.z, 0.0, 0.0, 0.0), e.norm(), 0.0)
            }
            Target::Pose(f) => {
                let e = f.p - st.tool.p;
                let w = rotation_vector(&(f.r * st.tool.r.transpose()));
                let wl = w * self.l_char;
                (
                    Vector6::new(e.x, e.y, e.z, wl.x, wl.y, wl.z),
                    e.norm(),
                    w.norm(),
                )
            }
        }
    }

    fn converged(&self, mm: f64, rad: f64) -> bool {
        mm <= self.opts.tol_mm && rad <= self.opts.tol_rad
    }

    /// Run from `seed` (clamped into the ranges). A descent that stalls short of the target is
    /// restarted from its end point kicked by [`KICK_RAD`] (at most [`STALL_RESTARTS`] times,
    /// all within `max_iterations`): at a singular pose whose error lies outside the range of
    /// `J` (e.g. a fully stretched elbow and a target nearer the shoulder) the step is zero,
    /// although bending any joint would bring the tool closer. If no descent converges, the one
    /// that ended nearest the target is returned.
    pub(crate) fn solve(&self, target: &Target, seed: &[f64]) -> Outcome {
        let n = self.robot.dof();
        let mut q = [0.0; MAX_DOF];
        for j in 0..n {
            q[j] = seed[j].clamp(self.lo[j], self.hi[j]);
        }
        let home = q;
        let mut used = 0;
        let mut best: Option<Outcome> = None;
        for restart in 0..=STALL_RESTARTS {
            let (mut o, stalled) = self.descend(target, q, self.opts.max_iterations - used);
            used += o.iterations;
            o.iterations = used;
            if o.converged {
                return self.toward_home(target, o, &home);
            }
            let miss = |o: &Outcome| o.residual_mm + o.residual_rad * self.l_char;
            if best.as_ref().is_none_or(|b| miss(&o) < miss(b)) {
                best = Some(o);
            }
            if !stalled || used >= self.opts.max_iterations || restart == STALL_RESTARTS {
                break;
            }
            // Alternate signs between joints, and swap them on the next restart, so that the
            // kicks bend neighbouring joints against each other (a stretched chain folds).
            for j in 0..n {
                let sign = if (j + restart) % 2 == 0 { 1.0 } else { -1.0 };
                q[j] = (o.q[j] + sign * KICK_RAD).clamp(self.lo[j], self.hi[j]);
            }
        }
        let mut b = best.expect("at least one descent ran");
        b.iterations = used;
        b
    }

    /// Step 5 from the converged `best`: null-space steps towards `home`, each followed by a
    /// descent, kept while they converge nearer `home` (within `max_iterations` in all).
    fn toward_home(&self, target: &Target, mut best: Outcome, home: &[f64; MAX_DOF]) -> Outcome {
        let n = self.robot.dof();
        let rows = task_rows(target);
        let dist = |q: &[f64; MAX_DOF]| (0..n).map(|j| (q[j] - home[j]).powi(2)).sum::<f64>();
        let mut used = best.iterations;
        for _ in 0..NULL_ROUNDS {
            if n <= rows || used >= self.opts.max_iterations {
                break;
            }
            // A joint at a range bound stays out of it: no null-space motion from there.
            if (0..n).any(|j| best.q[j] <= self.lo[j] || best.q[j] >= self.hi[j]) {
                break;
            }
            // Undamped: a converged solution the caller keeps is away from singularities.
            let st = self.robot.chain.forward(&best.q[..n]);
            let (e, _, _) = self.residual(target, &st);
            let jac = self.task_jacobian(&st, rows);
            let z = SVector::<f64, MAX_DOF>::from_fn(|j, _| if j < n { home[j] - best.q[j] } else { 0.0 });
            let mut active = [false; MAX_DOF];
            active[..n].fill(true);
            let Some(dq) = self.solve_with(&jac, &(jac * jac.transpose()), &e, Some(&z), rows, &active, n, 0.0) else { break };
            let big = dq.amax();
            if big <= self.opts.tol_rad {
                break; // stationary already
            }
            let scale = (MAX_STEP_RAD / big).min(1.0);
            let mut q = best.q;
            for j in 0..n {
                q[j] = (q[j] + scale * dq[j]).clamp(self.lo[j], self.hi[j]);
            }
            let (o, _) = self.descend(target, q, self.opts.max_iterations - used);
            used += o.iterations + 1;
            if !o.converged || dist(&o.q) >= dist(&best.q) {
                break;
            }
            best = o;
        }
        best.iterations = used;
        best
    }

    /// The task rows of the geometric Jacobian at `st`: the position rows, or all six with the
    /// orientation rows times the characteristic length (all rows mm/rad).
    fn task_jacobian(&self, st: &ChainState, rows: usize) -> SMatrix<f64, 6, MAX_DOF> {
        let mut jac = st.jacobian();
        if rows == 3 {
            jac.fixed_rows_mut::<3>(3).fill(0.0);
        } else {
            jac.fixed_rows_mut::<3>(3).scale_mut(self.l_char);
        }
        jac
    }

    /// At most `budget` damped Gauss-Newton iterations from `q` (inside the ranges); `true` with
    /// the outcome when it stopped because no step decreased the error.
    fn descend(&self, target: &Target, mut q: [f64; MAX_DOF], budget: usize) -> (Outcome, bool) {
        let n = self.robot.dof();
        let rows = task_rows(target);
        let mut st = self.robot.chain.forward(&q[..n]);
        let (mut e, mut mm, mut rad) = self.residual(target, &st);
        let out = |q: [f64; MAX_DOF], it, mm, rad, ok| Outcome {
            q,
            iterations: it,
            residual_mm: mm,
            residual_rad: rad,
            converged: ok,
        };
        for it in 0..budget {
            if self.converged(mm, rad) {
                return (out(q, it, mm, rad, true), false);
            }
            let Some(dq) = self.projected_step(&self.task_jacobian(&st, rows), &q, &e, rows) else {
                return (out(q, it, mm, rad, false), true);
            };
            match self.line_search(target, &q, &dq, e.norm()) {
                Some(x) => (q, st, e, mm, rad) = x,
                None => return (out(q, it + 1, mm, rad, false), true),
            }
        }
        let ok = self.converged(mm, rad);
        (out(q, budget, mm, rad, ok), false)
    }

    /// The step `dq` from `q` (capped at [`MAX_STEP_RAD`] per joint, clamped into the ranges),
    /// halved up to [`BACKTRACK_HALVINGS`] times until the task error is below `merit`: the new
    /// joints, their forward pass and residual.
    fn line_search(&self, target: &Target, q: &[f64; MAX_DOF], dq: &SVector<f64, MAX_DOF>, merit: f64) -> Option<([f64; MAX_DOF], ChainState, Vector6<f64>, f64, f64)> {
        let n = self.robot.dof();
        let big = dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut alpha = if big > MAX_STEP_RAD { MAX_STEP_RAD / big } else { 1.0 };
        for _ in 0..=BACKTRACK_HALVINGS {
            let mut qn = *q;
            for j in 0..n {
                qn[j] = (q[j] + alpha * dq[j]).clamp(self.lo[j], self.hi[j]);
            }
            let stn = self.robot.chain.forward(&qn[..n]);
            let (en, mmn, radn) = self.residual(target, &stn);
            if en.norm() < merit {
                return Some((qn, stn, en, mmn, radn));
            }
            alpha *= 0.5;
        }
        None
    }

    /// The DLS step with joints at their bounds frozen when the step pushes them outwards.
    fn projected_step(
        &self,
        jac: &SMatrix<f64, 6, MAX_DOF>,
        q: &[f64; MAX_DOF],
        e: &Vector6<f64>,
        rows: usize,
    ) -> Option<SVector<f64, MAX_DOF>> {
        let n = self.robot.dof();
        let mut active = [false; MAX_DOF];
        active[..n].fill(true);
        loop {
            let mut ja = *jac;
            for (j, _) in active.iter().enumerate().filter(|(_, &a)| !a) {
                ja.column_mut(j).fill(0.0);
            }
            let n_active = active.iter().filter(|&&a| a).count();
            if n_active == 0 {
                return None;
            }
            let dq = self.damped_step(&ja, e, rows, &active, n_active)?;
            let mut frozen = false;
            for j in 0..n {
                let outwards =
                    (q[j] <= self.lo[j] && dq[j] < 0.0) || (q[j] >= self.hi[j] && dq[j] > 0.0);
                if active[j] && outwards {
                    active[j] = false;
                    frozen = true;
                }
            }
            if !frozen {
                return Some(dq);
            }
        }
    }

    /// One damped least-squares step for the (column-masked) task Jacobian `ja`.
    fn damped_step(
        &self,
        ja: &SMatrix<f64, 6, MAX_DOF>,
        e: &Vector6<f64>,
        rows: usize,
        active: &[bool; MAX_DOF],
        n_active: usize,
    ) -> Option<SVector<f64, MAX_DOF>> {
        let g: Matrix6<f64> = ja * ja.transpose();
        // sigma_min over the min(rows, n_active) singular values J can have.
        let mut eig = [0.0; 6];
        if rows == 3 {
            let e3 = g
                .fixed_view::<3, 3>(0, 0)
                .into_owned()
                .symmetric_eigenvalues();
            eig[..3].copy_from_slice(e3.as_slice());
        } else {
            eig.copy_from_slice(g.symmetric_eigenvalues().as_slice());
        }
        let eig = &mut eig[..rows];
        eig.sort_unstable_by(|a, b| b.total_cmp(a));
        let sigma_min = eig[rows.min(n_active) - 1].max(0.0).sqrt();
        let eps = DAMP_SIGMA_REL * self.l_char;
        let lambda_max2 = (DAMP_LAMBDA_REL * self.l_char).powi(2);
        let lambda2 = if sigma_min < eps {
            (1.0 - (sigma_min / eps).powi(2)) * lambda_max2
        } else {
            0.0
        };
        // Near a singularity the undamped step is still taken when it is small (at most
        // MAX_STEP_RAD per joint): damping would only turn Gauss-Newton's quadratic convergence
        // into a crawl there. The damped step is for the large steps a singularity provokes.
        if lambda2 > 0.0 {
            if let Some(dq) = self.solve_with(ja, &g, e, None, rows, active, n_active, 0.0) {
                if dq.iter().all(|v| v.abs() <= MAX_STEP_RAD) {
                    return Some(dq);
                }
            }
        }
        // If the factorisation fails at lambda (numerically singular), retry at lambda_max.
        [lambda2, lambda_max2]
            .into_iter()
            .find_map(|l2| self.solve_with(ja, &g, e, None, rows, active, n_active, l2))
    }

    /// With `g = J J^T`: `J^T (g + l2 I)^-1 e`, or with null-space motion `z` (redundant only)
    /// `z + J^T (g + l2 I)^-1 (e - J z)`, or `(J^T J + l2 I)^-1 J^T e`; `None` if the
    /// factorisation fails.
    #[allow(clippy::too_many_arguments)]
    fn solve_with(
        &self,
        ja: &SMatrix<f64, 6, MAX_DOF>,
        g: &Matrix6<f64>,
        e: &Vector6<f64>,
        z: Option<&SVector<f64, MAX_DOF>>,
        rows: usize,
        active: &[bool; MAX_DOF],
        n_active: usize,
        l2: f64,
    ) -> Option<SVector<f64, MAX_DOF>> {
        let (z, e) = match z.filter(|_| n_active > rows) {
            Some(z) => (*z, e - ja * z),
            None => (SVector::zeros(), *e),
        };
        if n_active >= rows && rows == 3 {
            // Position task: the 3×3 block only.
            let a = g.fixed_view::<3, 3>(0, 0) + Matrix3::identity() * l2;
            let y = a.cholesky()?.solve(&e.fixed_rows::<3>(0).into_owned());
            Some(z + ja.fixed_rows::<3>(0).transpose() * y)
        } else if n_active >= rows {
            (g + Matrix6::identity() * l2).cholesky().map(|c| z + ja.transpose() * c.solve(&e))
        } else {
            let mut h = ja.transpose() * ja + SMatrix::<f64, MAX_DOF, MAX_DOF>::identity() * l2;
            for (j, _) in active.iter().enumerate().filter(|(_, &a)| !a) {
                h[(j, j)] = 1.0; // frozen or absent joint: dq_j = 0
            }
            h.cholesky().map(|c| c.solve(&(ja.transpose() * e)))
        }
    }
}

/// 3 for a position task, 6 for a pose.
fn task_rows(target: &Target) -> usize {
    match target {
        Target::Position(_) => 3,
        Target::Pose(_) => 6,
    }
}

/// The rotation vector (unit axis times angle in `[0, pi]`) of a rotation matrix, accurate at
/// every angle: `theta = atan2(|v|, (tr R - 1) / 2)` with `v = vee(R - R^T) / 2 = sin(theta) axis`.
/// (`acos` of the trace alone loses half the digits near 0 and pi: 1e-8 rad.) Beyond pi/2 the
/// axis comes from the symmetric part `(R + R^T) / 2 - cos(theta) I = (1 - cos theta) a a^T`.
pub(crate) fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let s = v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let theta = s.atan2(c);
    if c > 0.0 {
        // theta / sin(theta) -> 1 as s -> 0.
        return if s > 0.0 { v * (theta / s) } else { v };
    }
    let b = 0.5 * (r + r.transpose()) - Matrix3::identity() * c;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let denom = (b[(k, k)] * (1.0 - c)).max(0.0).sqrt();
    if denom == 0.0 {
        return v;
    }
    let a = b.column(k) / denom;
    if a.dot(&v) < 0.0 {
        -a * theta
    } else {
        a * theta
    }
}
