//! Stable inversion, paper sections 3 and 4: the bounded solution of the two-point boundary
//! value problem (19)-(20) and the stable inverse pair (desired state, `u_d`) of (21)-(22), for
//! any [`NormalForm`](crate::system::NormalForm) system and any
//! [`Reference`](crate::reference::Reference).
//!
//! Both methods work in the split coordinates `w = w* + T (z1, z2)` of (24), with `T` from the
//! linearisation at the starting output, and solve the coupled problem by Picard iteration: the
//! unstable part `z2` is integrated backward in time with the previous stable part fixed, then
//! the stable part `z1` forward in time with the new `z2` fixed, until `||z1 - z1^0||_inf` on a
//! check grid falls below a threshold. Each sweep is an integration of the full reference
//! dynamics (16), by Dormand-Prince 5(4) (RK45, the paper's integrator and the default of the
//! paper's method) or Dormand-Prince 8(5,3) (DOP853, the default of the exact method;
//! [`Integrator`]), whose other half is read from the previous sweep's dense output; sweeps stop
//! at the reference's breakpoints.
//!
//! * [`Method::Paper`]: steps 1-6 exactly as printed: `z2(tf) = 0` (with respect to the final
//!   equilibrium), `z2` backward from `tf` to the window start, `z1(t0) = 0`, `z1 = 0` before
//!   `t0`, `z1` forward from `t0` to the window end, `z2 = 0` after `tf`. The result is an
//!   approximation: before `t0` and after `tf` the halves are not solutions of the coupled
//!   equations, and the end condition belongs to the linearisation at the start output while
//!   the output ends at `y_d(tf)`.
//! * [`Method::Exact`]: both sweeps over the whole window; the boundary conditions are those of
//!   (20) linearised at the right equilibria: stable part of `w - w*(y_d(t0))` zero at the
//!   window start (`z1 = 0`), unstable part of `w - w*(y_d(tf))` with respect to the
//!   linearisation at the *final* output zero at the window end. The converged pair satisfies
//!   the reference dynamics on the whole window to integration accuracy, so the plant replays
//!   `y_d` open loop; the replay error is reported.
//!
//! * [`Method::Spectral`]: the exact method's boundary value problem without sweeps: piecewise
//!   Chebyshev collocation on the window (cut at the reference's breakpoints), iterated with the
//!   linearised zero dynamics as the preconditioner and Anderson mixing, pieces halved until
//!   their highest Chebyshev coefficients are below `rtol` of the solution's size (see
//!   `spectral/`). Where the nonlinearity is a small perturbation of the linearisation (the
//!   cart-pole: 782 evaluations against the sweeps' 8559, and a smaller error) it is the fast
//!   choice; where its iteration does not contract it reports a divergence, and the exact
//!   method, whose sweeps integrate each half's own nonlinearity, is the robust one.
//!
//! * [`Method::Modal`] (what [`Method::Auto`] is for a continuous linear plant): linear zero
//!   dynamics as a linear problem, the causal and anti-causal exponential convolutions of the
//!   reference in the split's modal coordinates; no iteration (termination
//!   `linear: exponential convolution`, no replay: the solution is exact to quadrature
//!   round-off, and the replay's explicit integration of a stiff or unstable linear plant
//!   would be the less accurate of the two and could fail where the inverse does not).
//!
//! Outside the window the inverse continues along the linearised manifolds (the tails, see
//! [`StableInverse`]), so it is defined for every `t`. The default window is sized from the
//! zero dynamics so that the tails are negligible at its ends ([`InversionOptions`]).
//!
//! # Modules
//!
//! The dependency graph of the modules below is acyclic: each one uses (in parentheses) only
//! modules listed before it, and nothing uses the dispatcher `solver` (doc links to the public
//! re-exports, such as [`invert`] from the options, aside):
//!
//! * `error`: [`InversionError`] (no inversion module).
//! * `options`, `grid`, `observer`, `note`: the options, the time grids, the observers and
//!   the notes of a result (error; `note` uses options).
//! * `monitor`: [`Termination`] and the termination test shared by both solvers
//!   (error, observer).
//! * `cheb_dense`: the spectral method's piecewise Chebyshev interpolant (no inversion module).
//! * `solution`: [`Half`], the tails and [`StableInverse`] (error, grid, options, monitor,
//!   cheb_dense).
//! * `replay`: the open-loop check (solution, grid, error).
//! * `report`: [`InversionReport`] (solution, monitor, options, error).
//! * `anderson`: Anderson mixing and the mixture of halves a sweep reads (solution).
//! * `problem`: [`PicardProblem`], the boundary value problem (error, note, options,
//!   solution).
//! * `half_sweep`: one sweep of the problem (problem, anderson, solution, options, error).
//! * `assemble`: the stable inverse from a solver's halves (problem, solution, replay,
//!   monitor, options, error).
//! * `sweeps`: the exact and the paper's method (problem, half_sweep, anderson, monitor,
//!   assemble, grid, observer, options, solution, error).
//! * `spectral`: the spectral method (problem, anderson, monitor, cheb_dense, assemble,
//!   solution, observer, options, error), with `spectral::collocation`, the mesh and the
//!   factored linear problem on it (no inversion module).
//! * `linear`: the exponential convolution of linear zero dynamics, [`Method::Modal`]
//!   (problem, assemble, cheb_dense, monitor, solution, error; the modal form of
//!   `plants::linear`).
//! * `solver`: [`invert`], the dispatcher (problem, sweeps, spectral, linear, assemble, note,
//!   observer, options, solution, error).

mod anderson;
mod assemble;
mod cheb_dense;
mod error;
mod grid;
mod half_sweep;
mod linear;
mod monitor;
mod note;
mod observer;
mod options;
mod problem;
mod replay;
mod report;
mod solution;
mod solver;
mod spectral;
mod sweeps;
pub mod vector;

pub use error::InversionError;
pub(crate) use grid::is_uniform_grid;
pub use grid::{check_grid, round_grid, uniform_grid, MAX_GRID_POINTS};
pub use monitor::Termination;
pub use observer::{Cancellable, IterationInfo, NoObserver, Observer};
pub use options::{Integrator, InversionOptions, Method, MIN_RTOL, STIFF};
pub(crate) use problem::Start;
pub use problem::{Part, PicardProblem};
pub use replay::{replay, Replay, MAX_REPLAY_SEGMENTS, REPLAY_GROWTH, REPLAY_MAX_STEPS};
pub use report::InversionReport;
pub use solution::{DesiredPoint, EvalHint, Half, PointOf, Samples, StableInverse};
pub use solver::invert;
pub(crate) use solver::invert_from;
pub use spectral::MAX_PIECES;
