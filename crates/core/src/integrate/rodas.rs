//! RODAS4: an L-stable, stiffly accurate Rosenbrock method of order 4 with an embedded
//! method of order 3 and a continuous extension of order 3, for stiff problems.
//!
//! # Method
//!
//! [`rodas4`] integrates `y' = f(t, y)`, `y(t0) = y0` up to `t1` (backward when
//! `t1 < t0`) with the 6-stage Rosenbrock method RODAS4 of Hairer & Wanner (*Solving
//! ODEs II*, §IV.7 and §VI.4; Hairer's code `rodas.f`, coefficient set `METH = 1`), in the
//! transformed form that needs no matrix-vector products. With the signed step `h`,
//! `J = ∂f/∂y (t, y)`, `f_t = ∂f/∂t (t, y)` and `γ = 1/4`, every stage solves one linear
//! system with the same matrix `E = I/(hγ) - J`:
//!
//! ```text
//! E u_i = f(t + c_i h, y + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij / h) u_j + d_i h f_t,  i = 1..6
//! ŷ     = y + a51 u1 + a52 u2 + a53 u3 + a54 u4 + u5      (embedded, order 3; = stage 6 argument)
//! y_new = ŷ + u6                                          (order 4)
//! err   = y_new - ŷ = u6
//! ```
//!
//! with `c = (0, 0.386, 0.21, 0.63, 1, 1)`, `d = (0.25, -0.1043, 0.1035, -0.0362, 0, 0)`
//! (`d_i = Σ_j γ_ij`, the row sums of the method's `Γ`: these terms make the method exact
//! for non-autonomous problems) and the `a_ij`, `c_ij` of `rodas.f`. The stage-5 and
//! stage-6 arguments are `y + Σ a_5j u_j` and `ŷ`, both at `c = 1`: the method is stiffly
//! accurate (`y_new` is the value of a last, seventh stage), hence L-stable (`R(∞) = 0`).
//! In the classical form `k_i = h f(y + Σ α_ij k_j) + h J Σ γ_ij k_j`, `y_new = y + Σ b_i
//! k_i`, the coefficients are `α = A Γ`, `b = Γᵀ m` with `Γ⁻¹ = I/γ - C`
//! (`C` = the strictly lower `c_ij`) and `m = (a51, a52, a53, a54, 1, 1)`; the unit tests
//! check the Rosenbrock order conditions of Hairer & Wanner (*Solving ODEs II*, §IV.7,
//! Table 7.1) in that form: all eight up to order 4 for `b`, the four up to order 3 for the
//! embedded `b̂ = Γᵀ (a51, .., a54, 1, 0)`, and the order-3 conditions of the continuous
//! extension at every `θ`.
//!
//! The Jacobian `(J, f_t)` is provided by the caller (analytic, or [`fd_jacobian`]) once
//! per accepted step, at its start `(t, y)` with `f(t, y)`; after a rejected step it is
//! reused and only `E` is factored again (LU with partial pivoting on the stack; a small
//! column-oriented factorisation that skips zero blocks, several times faster than
//! nalgebra's generic `LU` at `N = 18`).
//!
//! The error norm is the RMS norm of the other integrators,
//!
//! ```text
//! ‖err‖ = sqrt( (1/N) Σi ( u6_i / (atol + rtol max(|y_i|, |y_new_i|)) )² )
//! ```
//!
//! and a step is accepted iff `‖err‖ <= 1`. Step sizes (the controller shared with the explicit
//! methods, with this law) follow `rodas.f` (`fac1 = 5`,
//! `fac2 = 1/6`, `safe = 0.9`: the step shrinks at most by 5 and grows at most by 6):
//!
//! ```text
//! fac = clamp(‖err‖^(1/4) / safe, 1/6, 5),  h_new = h / fac
//! accepted, from the second accepted step on (predictive controller of Gustafsson):
//!     fac_gus = (h_acc / h) (‖err‖² / err_acc)^(1/4) / safe,  clamped to [1/6, 5]
//!     h_new = h / max(fac, fac_gus);   then h_acc = h, err_acc = max(‖err‖, 1e-2)
//! rejected: h_new = h / fac  (a non-finite norm shrinks by 5)
//! ```
//!
//! The step never grows right after a rejection, is capped by `h_max` and shortened (or
//! stretched by at most 1 %) so that the last step lands exactly on `t1`, as in
//! [`dopri5`](super::dopri5). The initial step is Hairer's `HINIT` heuristic for order 4
//! (one extra evaluation of `f`) unless `h_init` is given. With
//! [`Options::fixed_step`] there is no error control and the grid is `t0 + i h` (last
//! point exactly `t1`).
//!
//! If `E` is exactly singular (a zero pivot) the step is halved and retried, as in
//! `rodas.f`; after 5 consecutive singular matrices (or at once with fixed steps) the
//! integration ends with [`IntegrateError::SingularMatrix`].
//!
//! Every value of `f`, every Jacobian entry and every new state is checked for finiteness
//! ([`IntegrateError::NonFinite`]; for an entry `∂f_i/∂y_j` the reported index is
//! `i + N j`, for `∂f_i/∂t` it is `N² + i`); step-attempt count (`max_steps`) and step size
//! (`h_min`, and `0.1 |h| <= |t| ε`) are bounded as in `dopri5`.
//!
//! # Dense output
//!
//! Each accepted step gives a [`RodasStep`] (passed to the callback of
//! [`rodas4`]) holding `rodas.f`'s continuous extension (`CONTRO`), of order 3,
//! for `θ = (t - t_old) / h ∈ [0, 1]`:
//!
//! ```text
//! y(t_old + θh) ≈ (1-θ) y_old + θ (y_new + (1-θ) (q1 + θ q2))
//! q1 = Σ_{j<=5} h2j u_j,   q2 = Σ_{j<=5} h3j u_j
//! ```
//!
//! It interpolates `y_old` and `y_new`, so it is continuous across steps.
//! [`Options::dense`] is ignored: no [`DenseSolution`](super::DenseSolution) is kept
//! ([`Solution::dense`] is always `None`); sample the records in the callback instead.
//!
//! # Stiff accuracy
//!
//! The orders above are the classical ones (`|h λ|` moderate). For a stiff component
//! driven by a time-varying input (`y' = λ (y - g(t)) + g'(t)`, `|h λ| >> 1`, the
//! Prothero-Robinson situation) RODAS4 shows the order reduction known for Rosenbrock
//! methods of stage order 1: the error of that component at the step ends, and the error
//! estimate `u6`, fall only like `h^1..h^2`, and inside a step the continuous extension is
//! accurate to `O(h^3)` only (step ends stay stiffly accurate). The non-stiff components
//! keep order 4. Tight tolerances therefore cost many steps on such problems; the step-size
//! control does not see the interpolation error inside the steps.
//!
//! # Work and performance
//!
//! [`Stats`] counts the driver's own evaluations of `f` (`rhs_evals`), the calls of the
//! Jacobian closure (`jacobian_evals`) and the LU decompositions (`lu_decompositions`).
//! Evaluations of `f` made *inside* the Jacobian closure (for example by [`fd_jacobian`],
//! `N + 1` per call) are the closure's business and are not in `rhs_evals`.
//! Per piece, with `a` accepted and `r` rejected step attempts:
//! `rhs_evals = 1 (+ 1 for HINIT) + 5 (a + r - s) + (a - 1)` where `s` counts the attempts
//! skipped for a singular `E` (normally 0), `jacobian_evals = a`, `lu_decompositions =
//! a + r` (the Jacobian and `f` are not evaluated after the final step).
//!
//! With a static dimension there is no heap allocation per step: states, Jacobian and LU factors
//! are `SVector`/`SMatrix` on the stack.
//!
//! # Example
//!
//! ```
//! use stinv::integrate::{keep_going, rodas4, Options, SMatrix, SVector};
//! // A stiff linear system: eigenvalues -1 and -1e5.
//! let a = SMatrix::<f64, 2, 2>::new(-1.0, 0.0, 1e5, -1e5);
//! let f = |_t: f64, y: &SVector<f64, 2>| a * y;
//! let jac = |_t: f64, _y: &SVector<f64, 2>, _fy: &SVector<f64, 2>| (a, SVector::<f64, 2>::zeros());
//! let opts = Options::with_tolerances(1e-8, 1e-10);
//! let sol = rodas4(f, jac, 0.0, SVector::<f64, 2>::new(1.0, 0.0), 1.0, &[], &opts, keep_going)?;
//! assert!((sol.y_end[0] - (-1.0f64).exp()).abs() < 1e-7);
//! assert!(sol.stats.accepted < 200); // an explicit method needs > 10^4 steps
//! # Ok::<(), stinv::integrate::IntegrateError>(())
//! ```

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix, OVector, U1};

use super::controller::{GustafssonLaw, StepController, Verdict};
use super::driver::{
    check_finite, fixed_attempt, fixed_step_count, hinit, mean_square, norm_count, run_pieces,
    scaled, validate_run,
};
use super::error::first_non_finite;
use super::{Control, IntegrateError, Options, Solution, Stats, StepRecord};

// ---------------------------------------------------------------------------------------
// Coefficients of RODAS4 (Hairer's rodas.f, subroutine RODCOE, METH = 1).
// ---------------------------------------------------------------------------------------

/// Diagonal `γ` of the method.
pub(crate) const GAMMA: f64 = 0.25;

/// Nodes `c2, c3, c4` (`c1 = 0`, `c5 = c6 = 1`).
pub(crate) const C2: f64 = 0.386;
pub(crate) const C3: f64 = 0.21;
pub(crate) const C4: f64 = 0.63;

/// `d_i = Σ_j γ_ij`: weights of `h f_t` in the stages (`d5 = d6 = 0`).
pub(crate) const D1: f64 = 0.25;
pub(crate) const D2: f64 = -0.1043;
pub(crate) const D3: f64 = 0.1035;
pub(crate) const D4: f64 = -0.3620000000000023e-01;

/// Stage arguments `y + Σ a_ij u_j` (row 6 is row 5 with `a65 = 1`).
pub(crate) const A21: f64 = 0.1544e+01;
pub(crate) const A31: f64 = 0.9466785280815826;
pub(crate) const A32: f64 = 0.2557011698983284;
pub(crate) const A41: f64 = 0.3314825187068521e+01;
pub(crate) const A42: f64 = 0.2896124015972201e+01;
pub(crate) const A43: f64 = 0.9986419139977817;
pub(crate) const A51: f64 = 0.1221224509226641e+01;
pub(crate) const A52: f64 = 0.6019134481288629e+01;
pub(crate) const A53: f64 = 0.1253708332932087e+02;
pub(crate) const A54: f64 = -0.687886036105895;

/// Couplings `c_ij` (`Γ⁻¹ = I/γ - C`).
pub(crate) const C21: f64 = -0.56688e+01;
pub(crate) const C31: f64 = -0.2430093356833875e+01;
pub(crate) const C32: f64 = -0.2063599157091915;
pub(crate) const C41: f64 = -0.1073529058151375;
pub(crate) const C42: f64 = -0.9594562251023355e+01;
pub(crate) const C43: f64 = -0.2047028614809616e+02;
pub(crate) const C51: f64 = 0.7496443313967647e+01;
pub(crate) const C52: f64 = -0.1024680431464352e+02;
pub(crate) const C53: f64 = -0.3399990352819905e+02;
pub(crate) const C54: f64 = 0.117089089320616e+02;
pub(crate) const C61: f64 = 0.8083246795921522e+01;
pub(crate) const C62: f64 = -0.7981132988064893e+01;
pub(crate) const C63: f64 = -0.3152159432874371e+02;
pub(crate) const C64: f64 = 0.1631930543123136e+02;
pub(crate) const C65: f64 = -0.6058818238834054e+01;

/// Dense output `q1 = Σ h2j u_j`, `q2 = Σ h3j u_j` (`rodas.f`'s `D21..D35`).
pub(crate) const H21: f64 = 0.1012623508344586e+02;
pub(crate) const H22: f64 = -0.7487995877610167e+01;
pub(crate) const H23: f64 = -0.3480091861555747e+02;
pub(crate) const H24: f64 = -0.7992771707568823e+01;
pub(crate) const H25: f64 = 0.1025137723295662e+01;
pub(crate) const H31: f64 = -0.6762803392801253;
pub(crate) const H32: f64 = 0.6087714651680015e+01;
pub(crate) const H33: f64 = 0.1643084320892478e+02;
pub(crate) const H34: f64 = 0.2476722511418386e+02;
pub(crate) const H35: f64 = -0.6594389125716872e+01;

// Step-size controller (rodas.f defaults).
const SAFE: f64 = 0.9;
/// `1 / WORK(3)` with `WORK(3) = 0.2`: the step shrinks at most by 5.
const FAC1: f64 = 5.0;
/// `1 / WORK(4)` with `WORK(4) = 6`: the step grows at most by 6.
const FAC2: f64 = 1.0 / 6.0;
/// Lower bound of the remembered error of the predictive controller.
const ERRACC_MIN: f64 = 1e-2;
/// Consecutive singular iteration matrices tolerated (each halves the step).
const MAX_SINGULAR: usize = 5;
/// Order used by the initial-step heuristic.
const HINIT_ORDER: i32 = 4;

// ---------------------------------------------------------------------------------------
// Dense record
// ---------------------------------------------------------------------------------------

/// One accepted RODAS4 step: `rodas.f`'s 3rd-order continuous extension (`CONTRO`),
///
/// `y(t_old + θh) = (1-θ) r1 + θ (r2 + (1-θ) (r3 + θ r4))`, `θ = (t - t_old) / h ∈ [0, 1]`,
///
/// with `r = [y_old, y_new, q1, q2]`. `h` is signed (negative backward).
#[derive(Debug, Clone, PartialEq)]
pub struct RodasStep<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Time at the start of the step.
    pub t_old: f64,
    /// Signed step size (`t_new - t_old` up to rounding).
    pub h: f64,
    /// Coefficients: `r1 = y_old`, `r2 = y_new`, `r3 = q1 = Σ h2j u_j`,
    /// `r4 = q2 = Σ h3j u_j`.
    pub r: [OVector<f64, D>; 4],
}

impl<D: Dim> RodasStep<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Evaluate the continuous extension at `t` (not range checked; meaningful for `t`
    /// between `t_old` and `t_old + h`).
    #[inline(always)]
    pub fn eval(&self, t: f64) -> OVector<f64, D> {
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let [y0, y1, q1, q2] = &self.r;
        let mut out = OVector::<f64, D>::zeros_generic(y0.shape_generic().0, U1);
        for i in 0..y0.len() {
            out[i] = s1 * y0[i] + s * (y1[i] + s1 * (q1[i] + s * q2[i]));
        }
        out
    }
}

impl<D: Dim> StepRecord<D> for RodasStep<D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline(always)]
    fn t_old(&self) -> f64 {
        self.t_old
    }
    #[inline(always)]
    fn h(&self) -> f64 {
        self.h
    }
    #[inline(always)]
    fn eval(&self, t: f64) -> OVector<f64, D> {
        RodasStep::eval(self, t)
    }
}

// ---------------------------------------------------------------------------------------
// Finite-difference Jacobian
// ---------------------------------------------------------------------------------------

/// Forward-difference Jacobian `(∂f/∂y, ∂f/∂t)` at `(t, y)` with `fy = f(t, y)`, as in
/// `rodas.f`: column `j` from `(f(t, y + δ_j e_j) - fy) / δ_j` with
/// `δ_j = sqrt(ε max(1e-5, |y_j|))`, and `∂f/∂t ≈ (f(t + δ_t, y) - fy) / δ_t` with
/// `δ_t = sqrt(ε max(1e-5, |t|))` (`ε = f64::EPSILON`; the increments actually used are the
/// representable differences `(y_j + δ_j) - y_j`). `N + 1` evaluations of `f`.
///
/// The time difference looks forward (`t + δ_t`). For a right-hand side that is only
/// piecewise smooth in `t`, integrated *backward* with [`rodas4`], it reaches across
/// the break at the start of each piece: use [`fd_jacobian_masked`] with `t_dir = -1` there.
/// Pass `&mut f` to keep using `f` afterwards.
pub fn fd_jacobian<D: Dim, F>(
    f: F,
    t: f64,
    y: &OVector<f64, D>,
    fy: &OVector<f64, D>,
) -> (OMatrix<f64, D, D>, OVector<f64, D>)
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    fd_jacobian_masked(f, t, y, fy, None, 1.0)
}

/// [`fd_jacobian`] with two refinements: with `active = Some(mask)`, a right-hand side known
/// not to depend on the components `j` with `mask[j] == false` gets zero columns there without
/// evaluating `f` (components beyond the mask's length count as active; `None` is all active),
/// and the time difference is taken towards `t + t_dir δ_t` (`t_dir = -1.0` for a backward
/// integration keeps it inside the piece; any other value means `+1`).
/// `1 + (number of active components)` evaluations of `f`.
///
/// Use the mask only when the independence is structural (for example a controller state
/// that the right-hand side ignores); a wrong mask gives a wrong Jacobian, which costs a
/// Rosenbrock method its order and stability.
pub fn fd_jacobian_masked<D: Dim, F>(
    mut f: F,
    t: f64,
    y: &OVector<f64, D>,
    fy: &OVector<f64, D>,
    active: Option<&[bool]>,
    t_dir: f64,
) -> (OMatrix<f64, D, D>, OVector<f64, D>)
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let dim = y.shape_generic().0;
    let n = y.len();
    let mut jac = OMatrix::<f64, D, D>::zeros_generic(dim, dim);
    let mut yp = y.clone();
    for j in 0..n {
        if active.and_then(|m| m.get(j)) == Some(&false) {
            continue;
        }
        let ysafe = y[j];
        let delt = (f64::EPSILON * ysafe.abs().max(1e-5)).sqrt();
        yp[j] = ysafe + delt;
        let d = yp[j] - ysafe;
        let fp = f(t, &yp);
        let col = &mut jac.as_mut_slice()[n * j..n * (j + 1)];
        for ((c, &a), &b) in col.iter_mut().zip(fp.as_slice()).zip(fy.as_slice()) {
            *c = (a - b) / d;
        }
        yp[j] = ysafe;
    }
    let sign = if t_dir < 0.0 { -1.0 } else { 1.0 };
    let tp = t + sign * (f64::EPSILON * t.abs().max(1e-5)).sqrt();
    let d = tp - t;
    let ft = (f(tp, y) - fy) / d;
    (jac, ft)
}

// ---------------------------------------------------------------------------------------
// One step
// ---------------------------------------------------------------------------------------

/// The stage solutions `u1..u6` and the new state of one step.
struct Stages<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    u: [OVector<f64, D>; 6],
    y_new: OVector<f64, D>,
}

/// `Err(NonFinite)` for the first non-finite entry of the Jacobian (index `i + N j` for
/// `∂f_i/∂y_j`, `N² + i` for `∂f_i/∂t`).
#[inline(always)]
fn check_jacobian<D: Dim>(
    t: f64,
    jac: &OMatrix<f64, D, D>,
    ft: &OVector<f64, D>,
) -> Result<(), IntegrateError>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    let n = ft.len();
    if let Some((index, value)) = first_non_finite(jac.as_slice()) {
        return Err(IntegrateError::NonFinite { t, index, value });
    }
    match first_non_finite(ft.as_slice()) {
        None => Ok(()),
        Some((i, value)) => Err(IntegrateError::NonFinite {
            t,
            index: n * n + i,
            value,
        }),
    }
}

/// LU factors (partial pivoting, LAPACK-style row interchanges) of a small matrix, on the
/// stack.
///
/// Column-oriented loops over the column-major storage; updates with a zero pivot-row
/// entry or a zero right-hand side entry are skipped, so block structure (a zero block of
/// the Jacobian) is not paid for. nalgebra's generic `LU` took about a third of the run
/// time of the closed loop; this is several times faster for `N = 18`.
struct Lu<D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// `L` (unit diagonal, below) and `U` (on and above the diagonal).
    lu: OMatrix<f64, D, D>,
    /// Row interchanged with row `k` at step `k`.
    perm: OVector<usize, D>,
    /// `1 / U_kk` (a multiplication instead of a division on the back substitution's
    /// critical path).
    inv_diag: OVector<f64, D>,
}

impl<D: Dim> Lu<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    /// An empty buffer of dimension `dim` (factor it before solving).
    fn new(dim: D) -> Self {
        Self {
            lu: OMatrix::zeros_generic(dim, dim),
            perm: OVector::zeros_generic(dim, U1),
            inv_diag: OVector::zeros_generic(dim, U1),
        }
    }

    /// Factor `E = fac I - jac` in place; `false` if a pivot is exactly zero or not finite
    /// (the factors are then garbage).
    #[inline]
    fn factor_iteration(&mut self, jac: &OMatrix<f64, D, D>, fac: f64) -> bool {
        let n = self.inv_diag.len();
        let s = self.lu.as_mut_slice();
        for (e, &j) in s.iter_mut().zip(jac.as_slice()) {
            *e = -j;
        }
        for i in 0..n {
            s[i + n * i] += fac;
        }
        self.factor_in_place()
    }

    /// Factor the matrix held in `lu` in place.
    #[inline]
    fn factor_in_place(&mut self) -> bool {
        let n = self.inv_diag.len();
        let s = self.lu.as_mut_slice();
        for k in 0..n {
            let col = n * k;
            let mut p = k;
            let mut best = s[col + k].abs();
            for (i, v) in s[col + k + 1..col + n].iter().enumerate() {
                if v.abs() > best {
                    best = v.abs();
                    p = k + 1 + i;
                }
            }
            let usable = best > 0.0 && best.is_finite(); // false for NaN
            if !usable {
                return false;
            }
            self.perm[k] = p;
            if p != k {
                for j in 0..n {
                    s.swap(k + n * j, p + n * j);
                }
            }
            let inv = 1.0 / s[col + k];
            self.inv_diag[k] = inv;
            for l in &mut s[col + k + 1..col + n] {
                *l *= inv;
            }
            // Right-looking update of the trailing columns, skipping zero pivot-row entries.
            let (left, right) = s.split_at_mut(col + n);
            let lk = &left[col + k + 1..col + n];
            for cj in right.chunks_exact_mut(n) {
                let akj = cj[k];
                if akj != 0.0 {
                    for (a, &l) in cj[k + 1..].iter_mut().zip(lk) {
                        *a -= l * akj;
                    }
                }
            }
        }
        true
    }

    /// Solve `E x = b` in place with the factors.
    #[inline]
    fn solve(&self, b: &mut OVector<f64, D>) {
        let n = self.inv_diag.len();
        let s = self.lu.as_slice();
        let b = b.as_mut_slice();
        for (k, &p) in self.perm.iter().enumerate() {
            b.swap(k, p);
        }
        for k in 0..n {
            let bk = b[k];
            if bk != 0.0 {
                let lk = &s[n * k + k + 1..n * k + n];
                for (bi, &l) in b[k + 1..].iter_mut().zip(lk) {
                    *bi -= l * bk;
                }
            }
        }
        for k in (0..n).rev() {
            b[k] *= self.inv_diag[k];
            let bk = b[k];
            if bk != 0.0 {
                let uk = &s[n * k..n * k + k];
                for (bi, &u) in b[..k].iter_mut().zip(uk) {
                    *bi -= u * bk;
                }
            }
        }
    }
}

/// The six stages of a step from `(t, y)` with `fy = f(t, y)`, `ft = ∂f/∂t`, the
/// decomposed `E` and signed step `h`; `t_new` is the time of the `c = 1` stages
/// (`t + h`, or exactly `t1` on the last step). Five evaluations of `f`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stages<D: Dim, F>(
    f: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    fy: &OVector<f64, D>,
    ft: &OVector<f64, D>,
    lu: &Lu<D>,
    h: f64,
    t_new: f64,
) -> Result<Stages<D>, IntegrateError>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let solve = |mut b: OVector<f64, D>| -> OVector<f64, D> {
        lu.solve(&mut b);
        b
    };
    // `base + Σ_j c[j] v[j]` (the driver's combination with unit step: `1.0 * s` is exact).
    fn comb<D: Dim, const M: usize>(
        base: &OVector<f64, D>,
        c: [f64; M],
        v: [&OVector<f64, D>; M],
    ) -> OVector<f64, D>
    where
        DefaultAllocator: Allocator<D>,
    {
        super::driver::comb(base, 1.0, c, v)
    }
    let hi = 1.0 / h;
    let u1 = solve(comb(fy, [h * D1], [ft]));

    let t2 = t + C2 * h;
    let f2 = f(t2, &comb(y, [A21], [&u1]));
    check_finite(t2, &f2)?;
    let u2 = solve(comb(&f2, [hi * C21, h * D2], [&u1, ft]));

    let t3 = t + C3 * h;
    let f3 = f(t3, &comb(y, [A31, A32], [&u1, &u2]));
    check_finite(t3, &f3)?;
    let u3 = solve(comb(&f3, [hi * C31, hi * C32, h * D3], [&u1, &u2, ft]));

    let t4 = t + C4 * h;
    let f4 = f(t4, &comb(y, [A41, A42, A43], [&u1, &u2, &u3]));
    check_finite(t4, &f4)?;
    let u4 = solve(comb(
        &f4,
        [hi * C41, hi * C42, hi * C43, h * D4],
        [&u1, &u2, &u3, ft],
    ));

    let y5 = comb(y, [A51, A52, A53, A54], [&u1, &u2, &u3, &u4]);
    let f5 = f(t_new, &y5);
    check_finite(t_new, &f5)?;
    let u5 = solve(comb(
        &f5,
        [hi * C51, hi * C52, hi * C53, hi * C54],
        [&u1, &u2, &u3, &u4],
    ));

    // Embedded solution = stage-6 argument.
    let y6 = y5 + &u5;
    let f6 = f(t_new, &y6);
    check_finite(t_new, &f6)?;
    let u6 = solve(comb(
        &f6,
        [hi * C61, hi * C62, hi * C63, hi * C64, hi * C65],
        [&u1, &u2, &u3, &u4, &u5],
    ));
    let y_new = &y6 + &u6;
    check_finite(t_new, &y_new)?;
    Ok(Stages {
        u: [u1, u2, u3, u4, u5, u6],
        y_new,
    })
}

/// The dense record of an accepted step.
#[inline(always)]
fn record<D: Dim>(t: f64, h: f64, y: &OVector<f64, D>, s: &Stages<D>) -> RodasStep<D>
where
    DefaultAllocator: Allocator<D>,
{
    let [u1, u2, u3, u4, u5, _] = &s.u;
    RodasStep {
        t_old: t,
        h,
        r: [
            y.clone(),
            s.y_new.clone(),
            scaled(1.0, [H21, H22, H23, H24, H25], [u1, u2, u3, u4, u5]),
            scaled(1.0, [H31, H32, H33, H34, H35], [u1, u2, u3, u4, u5]),
        ],
    }
}

// ---------------------------------------------------------------------------------------
// Drivers
// ---------------------------------------------------------------------------------------

/// Integrate the (possibly stiff) `y' = f(t, y)` from `(t0, y0)` to `t1` with RODAS4,
/// restarting at every time of `breaks` strictly between `t0` and `t1`, calling `on_step` with
/// every accepted step's [`RodasStep`] (evaluate output times inside the step with
/// [`RodasStep::eval`]).
///
/// `jac(t, y, fy)` returns `(∂f/∂y, ∂f/∂t)` at `(t, y)`, given `fy = f(t, y)`; without an
/// analytic Jacobian use [`fd_jacobian`] (on a second handle to `f`, e.g. a shared
/// reference to a `Fn` closure). The direction follows the sign of `t1 - t0`; the run
/// ends exactly on `t1`. See the [module docs](self) for the method; [`Options::dense`]
/// is ignored (no dense solution is kept, [`Solution::dense`] is `None`).
///
/// The breaks are handled as by [`dopri5`](super::dopri5): each piece starts with a fresh
/// Jacobian, controller memory and initial step, and `f` and `jac` are evaluated one-sidedly at
/// the ends of a piece that are breaks (`t0` and `t1` included), so that a right-hand side that
/// jumps there (say `if t <= b { .. } else { .. }`) always sees the branch of the piece being
/// integrated: its first stage, its `c = 1` stages and the time difference of [`fd_jacobian`]
/// at the piece start stay on the piece's side (a difference across the jump would give an
/// `f_t` of the size `jump / sqrt(ε)` and stall the step-size control). On [`Control::Stop`]
/// the whole run ends at that step with [`Solution::stopped`] set; the stats are the sum over
/// the pieces.
///
/// # Errors
/// [`IntegrateError::InvalidTolerance`] (bad options), [`IntegrateError::InvalidSpan`],
/// [`IntegrateError::InvalidInitialState`], [`IntegrateError::NonFinite`] (`f` or the
/// Jacobian returned NaN/inf, or the state became non-finite),
/// [`IntegrateError::TooManySteps`], [`IntegrateError::StepSizeTooSmall`],
/// [`IntegrateError::SingularMatrix`].
#[allow(clippy::too_many_arguments)]
pub fn rodas4<D: Dim, F, J, S>(
    mut f: F,
    mut jac: J,
    t0: f64,
    y0: OVector<f64, D>,
    t1: f64,
    breaks: &[f64],
    opts: &Options,
    mut on_step: S,
) -> Result<Solution<D>, IntegrateError>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    J: FnMut(f64, &OVector<f64, D>, &OVector<f64, D>) -> (OMatrix<f64, D, D>, OVector<f64, D>),
    S: FnMut(&RodasStep<D>) -> Control,
{
    // Validate once, up front, also when there are breaks.
    validate_run(t0, &y0, t1, opts)?;
    run_pieces(t0, y0, t1, breaks, |one_sided, from, y, to, _| {
        // One-sided evaluation at the ends of the piece [from, to] that are breaks.
        let mut fp = |tt: f64, yy: &OVector<f64, D>| f(one_sided.at(tt), yy);
        let mut jp =
            |tt: f64, yy: &OVector<f64, D>, fy: &OVector<f64, D>| jac(one_sided.at(tt), yy, fy);
        let run = Run::start(&mut fp, &mut jp, from, y, to, opts)?;
        match opts.fixed_step {
            Some(h) => run.fixed(&mut fp, &mut jp, &mut on_step, h, opts),
            None => run.adaptive(&mut fp, &mut jp, &mut on_step, opts),
        }
    })
}

/// State of a run (one piece) in progress: at `(t, y)` with `fy = f(t, y)` and the
/// Jacobian `(jac, ft)` there.
struct Run<D: Dim>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    t: f64,
    y: OVector<f64, D>,
    fy: OVector<f64, D>,
    jac: OMatrix<f64, D, D>,
    ft: OVector<f64, D>,
    t1: f64,
    dir: f64,
    span: f64,
    stats: Stats,
    /// LU factors of the current iteration matrix (a buffer reused by every attempt).
    lu: Lu<D>,
}

impl<D: Dim> Run<D>
where
    DefaultAllocator: Allocator<D> + Allocator<D, D>,
{
    fn start<F, J>(
        f: &mut F,
        jac: &mut J,
        t0: f64,
        y0: OVector<f64, D>,
        t1: f64,
        opts: &Options,
    ) -> Result<Self, IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        J: FnMut(f64, &OVector<f64, D>, &OVector<f64, D>) -> (OMatrix<f64, D, D>, OVector<f64, D>),
    {
        let dir = validate_run(t0, &y0, t1, opts)?;
        let dim = y0.shape_generic().0;
        let fy = f(t0, &y0);
        check_finite(t0, &fy)?;
        let (j, ft) = jac(t0, &y0, &fy);
        check_jacobian(t0, &j, &ft)?;
        Ok(Self {
            t: t0,
            y: y0,
            fy,
            jac: j,
            ft,
            t1,
            dir,
            span: (t1 - t0).abs(),
            stats: Stats {
                rhs_evals: 1,
                jacobian_evals: 1,
                ..Stats::default()
            },
            lu: Lu::new(dim),
        })
    }

    fn finish(self, stopped: bool) -> Solution<D> {
        Solution {
            t_end: self.t,
            y_end: self.y,
            stats: self.stats,
            dense: None,
            stopped,
        }
    }

    /// Record an accepted step of signed size `h` ending at `t_new`, advance, and ask the
    /// callback.
    #[inline(always)]
    fn accept<S>(&mut self, h: f64, t_new: f64, s: Stages<D>, on_step: &mut S) -> Control
    where
        S: FnMut(&RodasStep<D>) -> Control,
    {
        self.stats.accepted += 1;
        let control = on_step(&record(self.t, h, &self.y, &s));
        self.t = t_new;
        self.y = s.y_new;
        control
    }

    /// `f` and the Jacobian at the new point, for the next step.
    #[inline(always)]
    fn refresh<F, J>(&mut self, f: &mut F, jac: &mut J) -> Result<(), IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        J: FnMut(f64, &OVector<f64, D>, &OVector<f64, D>) -> (OMatrix<f64, D, D>, OVector<f64, D>),
    {
        self.fy = f(self.t, &self.y);
        self.stats.rhs_evals += 1;
        check_finite(self.t, &self.fy)?;
        let (j, ft) = jac(self.t, &self.y, &self.fy);
        self.stats.jacobian_evals += 1;
        check_jacobian(self.t, &j, &ft)?;
        self.jac = j;
        self.ft = ft;
        Ok(())
    }

    fn adaptive<F, J, S>(
        mut self,
        f: &mut F,
        jac: &mut J,
        on_step: &mut S,
        opts: &Options,
    ) -> Result<Solution<D>, IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        J: FnMut(f64, &OVector<f64, D>, &OVector<f64, D>) -> (OMatrix<f64, D, D>, OVector<f64, D>),
        S: FnMut(&RodasStep<D>) -> Control,
    {
        let (rtol, atol) = (opts.rtol, opts.atol);
        let count = norm_count(self.y.len(), opts.norm_components);
        // `h` is a magnitude throughout; `dir * h` is the signed step.
        let law = GustafssonLaw::new(SAFE, FAC1, FAC2, ERRACC_MIN);
        let mut control = StepController::start(law, opts, self.span, |h_max| {
            self.stats.rhs_evals += 1;
            hinit(
                f,
                self.t,
                &self.y,
                &self.fy,
                self.t1,
                self.dir,
                h_max,
                atol,
                rtol,
                HINIT_ORDER,
            )
        })?;
        let mut n_singular = 0usize;
        loop {
            let (h, t_new, last) = control.attempt(
                self.stats.accepted + self.stats.rejected,
                opts.max_steps,
                self.t,
                self.t1,
                self.dir,
            )?;
            let hs = self.dir * h;
            self.stats.lu_decompositions += 1;
            if !self.lu.factor_iteration(&self.jac, 1.0 / (hs * GAMMA)) {
                // rodas.f: halve the step and retry, a few times.
                n_singular += 1;
                self.stats.rejected += 1;
                if n_singular >= MAX_SINGULAR {
                    return Err(IntegrateError::SingularMatrix { t: self.t, h: hs });
                }
                control.halve();
                continue;
            }
            n_singular = 0;
            let s = stages(f, self.t, &self.y, &self.fy, &self.ft, &self.lu, hs, t_new)?;
            self.stats.rhs_evals += 5;
            let err = mean_square(&s.u[5], &self.y, &s.y_new, atol, rtol, count).sqrt();
            match control.judge(err, self.t, self.dir)? {
                Verdict::Accept { next } => {
                    if self.accept(hs, t_new, s, on_step) == Control::Stop {
                        return Ok(self.finish(true));
                    }
                    if last {
                        return Ok(self.finish(false));
                    }
                    control.advance(next, self.t, self.dir)?;
                    self.refresh(f, jac)?;
                }
                Verdict::Reject => self.stats.rejected += 1,
            }
        }
    }

    fn fixed<F, J, S>(
        mut self,
        f: &mut F,
        jac: &mut J,
        on_step: &mut S,
        h: f64,
        opts: &Options,
    ) -> Result<Solution<D>, IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        J: FnMut(f64, &OVector<f64, D>, &OVector<f64, D>) -> (OMatrix<f64, D, D>, OVector<f64, D>),
        S: FnMut(&RodasStep<D>) -> Control,
    {
        let n = fixed_step_count(self.span, h);
        let t0 = self.t;
        for i in 1..=n {
            let (t_new, hs) = fixed_attempt(
                self.stats.accepted,
                opts.max_steps,
                (t0, self.t, self.t1),
                self.dir,
                (i, n, h),
            )?;
            self.stats.lu_decompositions += 1;
            if !self.lu.factor_iteration(&self.jac, 1.0 / (hs * GAMMA)) {
                return Err(IntegrateError::SingularMatrix { t: self.t, h: hs });
            }
            let s = stages(f, self.t, &self.y, &self.fy, &self.ft, &self.lu, hs, t_new)?;
            self.stats.rhs_evals += 5;
            if self.accept(hs, t_new, s, on_step) == Control::Stop {
                return Ok(self.finish(true));
            }
            if i < n {
                self.refresh(f, jac)?;
            }
        }
        Ok(self.finish(false))
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index-heavy tableau algebra reads best with indices
mod tests {
    use super::super::driver::next_toward;
    use super::*;
    use nalgebra::{Const, SMatrix, SVector};

    const S: usize = 6;
    type M6 = [[f64; S]; S];

    /// The transformed coefficients `A` (strictly lower, row 6 = row 5 with `a65 = 1`),
    /// `C` (strictly lower) and the weights `m` (order 4) and `m̂` (order 3) of `u`.
    fn transformed() -> (M6, M6, [f64; S], [f64; S]) {
        let mut a = [[0.0; S]; S];
        a[1][0] = A21;
        a[2][..2].copy_from_slice(&[A31, A32]);
        a[3][..3].copy_from_slice(&[A41, A42, A43]);
        a[4][..4].copy_from_slice(&[A51, A52, A53, A54]);
        a[5][..5].copy_from_slice(&[A51, A52, A53, A54, 1.0]);
        let mut c = [[0.0; S]; S];
        c[1][0] = C21;
        c[2][..2].copy_from_slice(&[C31, C32]);
        c[3][..3].copy_from_slice(&[C41, C42, C43]);
        c[4][..4].copy_from_slice(&[C51, C52, C53, C54]);
        c[5][..5].copy_from_slice(&[C61, C62, C63, C64, C65]);
        let m = [A51, A52, A53, A54, 1.0, 1.0];
        let mh = [A51, A52, A53, A54, 1.0, 0.0];
        (a, c, m, mh)
    }

    fn matmul(x: &M6, y: &M6) -> M6 {
        let mut out = [[0.0; S]; S];
        for i in 0..S {
            for j in 0..S {
                out[i][j] = (0..S).map(|k| x[i][k] * y[k][j]).sum();
            }
        }
        out
    }

    /// Classical form: `Γ` (lower, diagonal γ), `α = A Γ`, `b = Γᵀ m`, `b̂ = Γᵀ m̂`.
    struct Classical {
        gamma: M6,
        alpha: M6,
        b: [f64; S],
        bh: [f64; S],
    }

    fn classical() -> Classical {
        let (a, c, m, mh) = transformed();
        // Γ⁻¹ = I/γ - C, lower triangular: invert by forward substitution.
        let mut gi = [[0.0; S]; S];
        for i in 0..S {
            for j in 0..S {
                gi[i][j] = if i == j { 1.0 / GAMMA } else { -c[i][j] };
            }
        }
        let mut g = [[0.0; S]; S];
        for j in 0..S {
            g[j][j] = GAMMA;
            for i in j + 1..S {
                let s: f64 = (j..i).map(|k| gi[i][k] * g[k][j]).sum();
                g[i][j] = -s * GAMMA;
            }
        }
        let id = matmul(&gi, &g);
        for (i, row) in id.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-12, "Γ⁻¹ Γ [{i}][{j}] = {v}");
            }
        }
        let alpha = matmul(&a, &g);
        let w = |m: &[f64; S]| -> [f64; S] {
            std::array::from_fn(|j| (0..S).map(|i| m[i] * g[i][j]).sum())
        };
        Classical {
            gamma: g,
            alpha,
            b: w(&m),
            bh: w(&mh),
        }
    }

    /// Residuals of the Rosenbrock order conditions (Hairer & Wanner II, Table IV.7.1) for
    /// weights `b`, orders 1..=4 (1 + 1 + 2 + 4 conditions), with `β = α + Γ` off the
    /// diagonal, `β'_i = Σ_{j<i} β_ij`, `α_i = Σ_j α_ij`.
    fn order_residuals(k: &Classical, b: &[f64; S]) -> Vec<(usize, f64)> {
        let g = GAMMA;
        let beta: M6 = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if j < i {
                    k.alpha[i][j] + k.gamma[i][j]
                } else {
                    0.0
                }
            })
        });
        let ai: [f64; S] = std::array::from_fn(|i| k.alpha[i].iter().sum());
        let bp: [f64; S] = std::array::from_fn(|i| beta[i].iter().sum());
        let mv = |m: &M6, v: &[f64; S]| -> [f64; S] {
            std::array::from_fn(|i| (0..S).map(|j| m[i][j] * v[j]).sum())
        };
        let dot = |u: &[f64; S], v: &[f64; S]| -> f64 { (0..S).map(|i| u[i] * v[i]).sum() };
        let pw = |v: &[f64; S], p: i32| -> [f64; S] { std::array::from_fn(|i| v[i].powi(p)) };
        let bbp = mv(&beta, &bp);
        let abp: [f64; S] = std::array::from_fn(|i| ai[i] * mv(&k.alpha, &bp)[i]);
        vec![
            (1, b.iter().sum::<f64>() - 1.0),
            (2, dot(b, &bp) - (0.5 - g)),
            (3, dot(b, &pw(&ai, 2)) - 1.0 / 3.0),
            (3, dot(b, &bbp) - (1.0 / 6.0 - g + g * g)),
            (4, dot(b, &pw(&ai, 3)) - 0.25),
            (4, dot(b, &abp) - (1.0 / 8.0 - g / 3.0)),
            (4, dot(b, &mv(&beta, &pw(&ai, 2))) - (1.0 / 12.0 - g / 3.0)),
            (
                4,
                dot(b, &mv(&beta, &bbp)) - (1.0 / 24.0 - g / 2.0 + 1.5 * g * g - g * g * g),
            ),
        ]
    }

    #[test]
    fn nodes_and_time_weights_are_the_row_sums() {
        let k = classical();
        let c = [0.0, C2, C3, C4, 1.0, 1.0];
        let d = [D1, D2, D3, D4, 0.0, 0.0];
        for i in 0..S {
            let ai: f64 = k.alpha[i].iter().sum();
            let gi: f64 = k.gamma[i].iter().sum();
            assert!((ai - c[i]).abs() < 1e-14, "alpha row {i}: {ai} vs {}", c[i]);
            assert!((gi - d[i]).abs() < 1e-14, "gamma row {i}: {gi} vs {}", d[i]);
        }
    }

    #[test]
    fn main_method_has_order_four() {
        let k = classical();
        for (order, r) in order_residuals(&k, &k.b) {
            assert!(r.abs() < 1e-13, "order-{order} condition: residual {r:e}");
        }
    }

    #[test]
    fn embedded_method_has_order_three_not_four() {
        let k = classical();
        let res = order_residuals(&k, &k.bh);
        for &(order, r) in &res {
            if order <= 3 {
                assert!(r.abs() < 1e-13, "order-{order} condition: residual {r:e}");
            }
        }
        assert!(res.iter().any(|&(o, r)| o == 4 && r.abs() > 1e-3));
    }

    /// Stability function `R(z) = 1 + z bᵀ (I - z B)⁻¹ 1`, `B = α + Γ` (lower triangular).
    fn stability(k: &Classical, b: &[f64; S], z: (f64, f64)) -> (f64, f64) {
        type Cx = (f64, f64);
        let mul = |a: Cx, b: Cx| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let div = |a: Cx, b: Cx| {
            let d = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
        };
        // Solve (I - z B) x = 1 by forward substitution.
        let mut x = [(0.0, 0.0); S];
        for i in 0..S {
            let mut rhs = (1.0, 0.0);
            for (j, xj) in x.iter().enumerate().take(i) {
                let bij = k.alpha[i][j] + k.gamma[i][j];
                let t = mul(mul(z, (bij, 0.0)), *xj);
                rhs = (rhs.0 + t.0, rhs.1 + t.1);
            }
            let diag = (1.0 - z.0 * k.gamma[i][i], -z.1 * k.gamma[i][i]);
            x[i] = div(rhs, diag);
        }
        let s = x.iter().zip(b).fold((0.0, 0.0), |acc, (xi, bi)| {
            (acc.0 + bi * xi.0, acc.1 + bi * xi.1)
        });
        let zs = mul(z, s);
        (1.0 + zs.0, zs.1)
    }

    #[test]
    fn l_stable_and_stiffly_accurate() {
        let k = classical();
        // b = last row of α + Γ ... i.e. y_new is the last stage: b_i = α_6i + γ_6i.
        for j in 0..S {
            let last = k.alpha[5][j] + k.gamma[5][j];
            assert!((k.b[j] - last).abs() < 1e-13, "b[{j}] {} vs {last}", k.b[j]);
        }
        // R(-inf) = 0 and |R(iy)| <= 1 (A-stability on the imaginary axis), |R(x)| < 1.
        let r = stability(&k, &k.b, (-1e12, 0.0));
        assert!(r.0.abs() < 1e-9 && r.1.abs() < 1e-9, "R(-inf) = {r:?}");
        for j in 0..=400 {
            let y = 10f64.powf(-3.0 + 0.02 * j as f64);
            let (re, im) = stability(&k, &k.b, (0.0, y));
            assert!(
                re * re + im * im <= 1.0 + 1e-12,
                "|R({y}i)|² = {}",
                re * re + im * im
            );
            let (re, _) = stability(&k, &k.b, (-y, 0.0));
            assert!(re.abs() < 1.0, "R(-{y}) = {re}");
        }
        // Small z: R(z) ≈ e^z to order 4.
        let z = 1e-2;
        let (re, _) = stability(&k, &k.b, (z, 0.0));
        assert!((re - z.exp()).abs() < 1e-11, "{re} vs {}", z.exp());
    }

    /// The continuous extension satisfies the order-3 conditions at every θ.
    #[test]
    fn dense_output_has_order_three() {
        let k = classical();
        let (_, _, m, _) = transformed();
        let h2 = [H21, H22, H23, H24, H25, 0.0];
        let h3 = [H31, H32, H33, H34, H35, 0.0];
        let g = GAMMA;
        for j in 0..=10 {
            let th = j as f64 / 10.0;
            let w: [f64; S] = std::array::from_fn(|i| {
                th * m[i] + th * (1.0 - th) * h2[i] + th * th * (1.0 - th) * h3[i]
            });
            let bt: [f64; S] =
                std::array::from_fn(|jj| (0..S).map(|i| w[i] * k.gamma[i][jj]).sum());
            // The order conditions with 1/γ(t) replaced by θ^|t| / γ(t) (and the γ
            // polynomials accordingly): scale them from the θ = 1 form.
            let ai: [f64; S] = std::array::from_fn(|i| k.alpha[i].iter().sum());
            let bp: [f64; S] =
                std::array::from_fn(|i| (0..i).map(|jj| k.alpha[i][jj] + k.gamma[i][jj]).sum());
            let bbp: [f64; S] = std::array::from_fn(|i| {
                (0..i)
                    .map(|jj| (k.alpha[i][jj] + k.gamma[i][jj]) * bp[jj])
                    .sum()
            });
            let dot = |u: &[f64; S], v: &[f64; S]| -> f64 { (0..S).map(|i| u[i] * v[i]).sum() };
            let ai2: [f64; S] = std::array::from_fn(|i| ai[i] * ai[i]);
            let res = [
                bt.iter().sum::<f64>() - th,
                dot(&bt, &bp) - (th * th / 2.0 - g * th),
                dot(&bt, &ai2) - th.powi(3) / 3.0,
                dot(&bt, &bbp) - (th.powi(3) / 6.0 - g * th * th + g * g * th),
            ];
            for (i, r) in res.iter().enumerate() {
                assert!(r.abs() < 1e-13, "theta {th}, condition {i}: {r:e}");
            }
        }
    }

    #[test]
    fn next_toward_moves_one_ulp() {
        for x in [1.0, -1.0, 2.5e-3, -7.0e5] {
            let up = next_toward(x, 1.0);
            let down = next_toward(x, -1.0);
            assert!(up > x && down < x, "{x}: {down} {up}");
            assert_eq!(next_toward(up, -1.0), x);
            assert_eq!(next_toward(down, 1.0), x);
        }
        assert!(next_toward(0.0, 1.0) > 0.0 && next_toward(0.0, -1.0) < 0.0);
        assert_eq!(next_toward(1.0, 1.0), 1.0 + f64::EPSILON);
    }

    #[test]
    fn lu_solves_and_detects_singularity() {
        let a = SMatrix::<f64, 4, 4>::from_fn(|i, j| {
            ((i * 7 + j * 3) % 5) as f64 - 1.5 + if i == j { 0.0 } else { 0.1 * j as f64 }
        });
        let b = SVector::<f64, 4>::new(1.0, -2.0, 0.5, 3.0);
        let factor = |m: SMatrix<f64, 4, 4>| {
            let mut lu = Lu::new(Const::<4>);
            // E = fac I - jac with fac = 0 and jac = -m.
            lu.factor_iteration(&(-m), 0.0).then_some(lu)
        };
        let lu = factor(a).expect("regular");
        let mut x = b;
        lu.solve(&mut x);
        assert!(
            (a * x - b).amax() < 1e-12,
            "residual {}",
            (a * x - b).amax()
        );
        // Block structure with zeros: a block-diagonal matrix and a zero right-hand side block.
        let mut blk = SMatrix::<f64, 4, 4>::zeros();
        blk.fixed_view_mut::<2, 2>(0, 0)
            .copy_from(&SMatrix::<f64, 2, 2>::new(0.0, 2.0, 3.0, 1.0));
        blk[(2, 2)] = 4.0;
        blk[(3, 3)] = 5.0;
        let lu = factor(blk).expect("regular");
        let mut x = SVector::<f64, 4>::new(2.0, 4.0, 0.0, 0.0);
        lu.solve(&mut x);
        assert!((blk * x - SVector::<f64, 4>::new(2.0, 4.0, 0.0, 0.0)).amax() < 1e-15);
        let mut sing = a;
        let r0 = sing.row(0).into_owned();
        sing.set_row(2, &(r0 * 2.0));
        // Exactly dependent rows need not give an exactly zero pivot; a zero column does.
        sing.set_column(1, &SVector::<f64, 4>::zeros());
        assert!(factor(sing).is_none());
        let mut nan = a;
        nan[(0, 0)] = f64::NAN;
        nan.set_column(1, &SVector::<f64, 4>::zeros());
        assert!(factor(nan).is_none());
        // Zero blocks and row interchanges together, against nalgebra's LU.
        let m = SMatrix::<f64, 8, 8>::from_fn(|i, j| {
            let v = ((i * 5 + j * 11) % 7) as f64 - 3.0;
            if (i < 5) == (j < 5) || (i >= 5 && j < 5) {
                v + 0.3 * (i as f64 - j as f64)
            } else {
                0.0
            }
        });
        let rhs =
            SVector::<f64, 8>::from_fn(|i, _| (i as f64 - 2.5) * if i < 5 { 1.0 } else { 0.0 });
        let mut lu8 = Lu::new(Const::<8>);
        assert!(lu8.factor_iteration(&(-m), 0.0));
        let mut x8 = rhs;
        lu8.solve(&mut x8);
        let want = m.lu().solve(&rhs).expect("regular");
        assert!((x8 - want).amax() < 1e-12, "{x8} vs {want}");
        // The shift: fac I - jac.
        let mut lu = Lu::new(Const::<4>);
        assert!(lu.factor_iteration(&a, 3.0));
        let mut x = b;
        lu.solve(&mut x);
        let e = SMatrix::<f64, 4, 4>::identity() * 3.0 - a;
        assert!((e * x - b).amax() < 1e-12);
    }

    #[test]
    fn fd_jacobian_of_a_known_function() {
        let f = |t: f64, y: &SVector<f64, 2>| {
            SVector::<f64, 2>::new(y[0] * y[1] + t * t, (2.0 * y[0]).sin() - 3.0 * t * y[1])
        };
        let (t, y) = (0.7, SVector::<f64, 2>::new(0.3, -1.2));
        let fy = f(t, &y);
        let (j, ft) = fd_jacobian(f, t, &y, &fy);
        let exact = SMatrix::<f64, 2, 2>::new(y[1], y[0], 2.0 * (2.0 * y[0]).cos(), -3.0 * t);
        let exact_t = SVector::<f64, 2>::new(2.0 * t, -3.0 * y[1]);
        assert!((j - exact).amax() < 1e-6, "{j} vs {exact}");
        assert!((ft - exact_t).amax() < 1e-6, "{ft} vs {exact_t}");
        // Masked: the second column is declared independent and left zero.
        let (jm, ftb) = fd_jacobian_masked(f, t, &y, &fy, Some(&[true, false]), -1.0);
        assert_eq!(jm[(0, 1)], 0.0);
        assert_eq!(jm.column(0), j.column(0));
        assert!((ftb - exact_t).amax() < 1e-6, "backward difference {ftb}");
        assert!(ftb != ft);
    }
}
