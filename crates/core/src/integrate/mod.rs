//! Runge-Kutta integration forward and backward in time: the explicit Dormand-Prince pairs 5(4)
//! ([`dopri5`]) and 8(5,3) ([`dop853`]) with dense output, and, for stiff problems, the
//! Rosenbrock method RODAS4 ([`rodas4`]; see the [`rodas` module docs](rodas) for its formulas).
//!
//! States are nalgebra vectors [`OVector<f64, D>`](OVector) of any dimension `D`: a static one
//! ([`SVector<f64, N>`](SVector), `D = Const<N>`, on the stack, no heap allocation per step) or
//! one known only at run time ([`DVector<f64>`](DVector), `D = Dyn`). The same code serves both.
//!
//! Three entry points, one per method, with the same shape: the right-hand side, the span, the
//! *breakpoints* where the right-hand side is not smooth (the integration restarts there), the
//! [`Options`], and a step callback (a closure that sees each accepted step's dense record and
//! may stop the run, or [`keep_going`]). RODAS4 takes the Jacobian as well.
//!
//! # Method
//!
//! [`dopri5`] integrates `y' = f(t, y)`, `y(t0) = y0` up to `t1` (backward when
//! `t1 < t0`) with the explicit 7-stage Dormand-Prince pair of orders 5 and 4
//! (Dormand & Prince 1980), following Hairer's `DOPRI5` code (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, §II.4–II.6). With the signed step `h`:
//!
//! ```text
//! k1 = f(t, y)                                   (= k7 of the previous step: FSAL)
//! ki = f(t + ci h, y + h Σ_{j<i} aij kj),  i = 2..6
//! y_new = y + h Σ bi ki                          (5th order; local extrapolation)
//! k7 = f(t + h, y_new)
//! err   = y5 - y4 = h Σ ei ki,  ei = bi - b̂i    (embedded 4th-order estimate)
//! ```
//!
//! with `c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1)` and the usual tableau. The error norm is
//!
//! ```text
//! ‖err‖ = sqrt( (1/N) Σi ( err_i / (atol + rtol max(|y_i|, |y_new_i|)) )² )
//! ```
//!
//! and a step is accepted iff `‖err‖ <= 1`. Step sizes follow Hairer's PI controller
//! (Lund stabilisation): with `fac11 = ‖err‖^(0.2 - 0.75 β)`, `β = 0.04`,
//!
//! ```text
//! accepted:  h_new = h / clamp(fac11 / facold^β / 0.9, 1/10, 5),  facold = max(‖err‖, 1e-4)
//! rejected:  h_new = h / min(5, fac11 / 0.9)
//! ```
//!
//! (`facold` starts at `1e-4`), the step never grows right after a rejection, is capped
//! by `h_max` and shortened (or stretched by at most 1 %) so that the last step lands
//! exactly on `t1`. The initial step is Hairer's `HINIT` heuristic (one extra evaluation
//! of `f`) unless `h_init` is given. With [`Options::fixed_step`] there is no error
//! control and the grid is `t0 + i h` (last point exactly `t1`).
//!
//! Every value of `f` and every new state is checked for finiteness
//! ([`IntegrateError::NonFinite`]); step-attempt count (`max_steps`) and step size
//! (`h_min`, and `0.1 |h| <= |t| ε`) are bounded, so a hopeless problem returns an error
//! promptly instead of hanging.
//!
//! # DOP853
//!
//! [`dop853`] uses the explicit 12-stage pair of order 8 of Dormand & Prince (Prince & Dormand
//! 1981), as in
//! Hairer's `dop853.f` (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.10):
//!
//! ```text
//! k1 = f(t, y)                                   (= k13 of the previous step: FSAL)
//! ki = f(t + ci h, y + h Σ_{j<i} aij kj),  i = 2..12
//! y_new = y + h Σ bi ki                          (8th order)
//! k13 = f(t + h, y_new)
//! ```
//!
//! The error is estimated from two embedded solutions, of orders 5 and 3
//! (`err5 = Σ e5_i k_i`, `err3 = Σ e3_i k_i`, scaled by `sk = atol + rtol max(|y|, |y_new|)`):
//!
//! ```text
//! ‖err‖ = |h| ‖err5‖² / sqrt( N (‖err5‖² + 0.01 ‖err3‖²) )
//! ```
//!
//! which behaves like an 8th-order estimate (`expo1 = 1/8`). Controller constants are Hairer's
//! defaults for `DOP853`: `safe = 0.9`, `fac1 = 0.333`, `fac2 = 6`, `beta = 0`.
//!
//! The dense record of an accepted step costs three more evaluations (`k14..k16`) and gives
//! Hairer's `CONTD8` (order 7): `r0 = y_old`, `r1 = Δy`, `r2 = h k1 - Δy`,
//! `r3 = 2 Δy - h (k1 + k13)`, `r4..r7 = h Σ d_{m,i} k_i`, in the nested form of
//! [`DenseStep`] with `K = 8`.
//!
//! # Dense output
//!
//! For each accepted step from `t_old` with step `h` the record [`DenseStep`] holds the
//! coefficients of Hairer's 4th-order continuous extension (`CONTD5`), for
//! `theta = (t - t_old) / h ∈ [0, 1]`:
//!
//! ```text
//! y(t_old + θh) ≈ r1 + θ (r2 + (1-θ) (r3 + θ (r4 + (1-θ) r5)))
//! r1 = y_old,  r2 = y_new - y_old,  r3 = h k1 - r2,  r4 = r2 - h k7 - r3,
//! r5 = h (d1 k1 + d3 k3 + d4 k4 + d5 k5 + d6 k6 + d7 k7)
//! ```
//!
//! It interpolates `y_old`, `y_new`, `k1` and `k7` at the ends, so it is continuous
//! across steps. [`DenseSolution`] keeps the records in integration order, evaluates by
//! binary search ([`DenseSolution::eval`]) or with an O(1) cursor for monotone queries
//! in either direction ([`DenseSolution::eval_hint`]).
//!
//! # Performance
//!
//! With a static dimension there is no heap allocation per step: states are `SVector`s on the
//! stack; the only allocation is the amortised growth of the dense-output vectors (initial
//! capacity estimated from the first step, or exact for fixed steps). With `Dyn` every stage
//! allocates its vector (a few tens of allocations per step).
//!
//! # Example
//!
//! ```
//! use stinv::integrate::{dopri5, keep_going, DVector, Options, SVector};
//! // Harmonic oscillator, backward from t = 0 to t = -1.
//! let f = |_t: f64, y: &SVector<f64, 2>| SVector::<f64, 2>::new(y[1], -y[0]);
//! let y0 = SVector::<f64, 2>::new(1.0, 0.0);
//! let sol = dopri5(f, 0.0, y0, -1.0, &[], &Options::default(), keep_going)?;
//! assert!((sol.y_end[0] - (-1.0f64).cos()).abs() < 1e-7);
//! let dense = sol.dense.as_ref().expect("dense output is on by default");
//! assert!((dense.eval(-0.5)?[1] - 0.5f64.sin()).abs() < 1e-7);
//!
//! // The same with a dimension known at run time.
//! let g = |_t: f64, y: &DVector<f64>| DVector::from_vec(vec![y[1], -y[0]]);
//! let sol = dopri5(g, 0.0, DVector::from_vec(vec![1.0, 0.0]), -1.0, &[], &Options::default(), keep_going)?;
//! assert!((sol.y_end[0] - (-1.0f64).cos()).abs() < 1e-7);
//! # Ok::<(), stinv::integrate::IntegrateError>(())
//! ```

mod controller;
mod dense;
mod dop853;
mod dopri5;
mod driver;
pub(crate) use driver::next_toward;
mod error;
mod options;
pub mod rodas;
mod solution;

pub use nalgebra::{Const, DMatrix, DVector, Dyn, OMatrix, OVector, SMatrix, SVector, U1, U2};

pub use dense::{DenseSolution, DenseStep, StepRecord};
pub use dop853::{dop853, dop853_step};
pub use dopri5::{dopri5, dopri5_step};
pub use error::IntegrateError;
pub use options::Options;
pub use rodas::{fd_jacobian, fd_jacobian_masked, rodas4, RodasStep};
pub use solution::{keep_going, Control, RawStep, Solution, Stats};
