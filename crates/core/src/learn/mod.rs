//! Learning on the true plant: inversion-based iterative learning control (ILC).
//!
//! The feedforward is improved trial by trial on the *true* plant (a configuration's
//! `[plant]`, as `simulate` and `sweep` use it), with the configuration's feedback or open
//! loop:
//!
//! ```text
//! u_{k+1} = u_k + L e_k,    e_k = y_d - y_k  (sampled on the run's grid),
//! ```
//!
//! trial 0 being the nominal model's stable inverse. The learning filter `L` is, by
//! [`LearnOptions::linearisation`], the stable inverse of the **model's linearisation at rest**
//! (`rest`, the default: at `y_d(t_start)`, a linear plant `(A, b, c, d)` from exact
//! Jacobians), applied to the error as a reference: the sampled error goes through the quintic
//! interpolating spline ([`SampledReference`](crate::reference::SampledReference)) and the
//! linear stable inverse gives `(dx, du)`, its state and input; or the stable inverse of the
//! model's **linearisation along the desired trajectory** (`trajectory`): the derivative
//! `d/d eps Inv(y_d + eps e)` of the model's exact inverse, by a central difference of two
//! inversions per update ([`LinearisationKind::Trajectory`], its step and truncation error).
//! Both the feedforward input and the desired state the feedback acts on are corrected
//! (`u_d += du`, `x_d += dx`), so that the feedback does not fight the learned input: for a
//! linear plant equal to its model, the corrected pair is again an exact trajectory of the
//! model, and the closed loop follows it. Since `L` is linear,
//! `u_k = u_0 + L (e_0 + .. + e_{k-1})`: one correction per trial, of the summed errors.
//!
//! The learning converges where `|1 - G_true(jw) / G_lin(jw)| < 1` on the error's band
//! (design.md; `G_lin` the filter's plant). On the shipped examples the two linearisations
//! learn alike (the tests: the cart-pole with a 20 % heavier pole falls 21,000x in 10 trials
//! with either; the robot with `k3 = 8.4`, run from its inverse's window start, 15,000x in 3),
//! so the default is the cheaper `rest`. For a linear plant whose gain is `k` times the
//! model's, run open loop, the error contracts by exactly `|1 - k|` per trial. A run that
//! starts the plant at rest where the inverse is not (the robot's fixed span `[0.5, 3]` s
//! starts inside its pre-actuation) keeps an error this learning does not remove (the robot
//! stalls after a 3.9x fall with either filter): start it at the inverse's window.
//!
//! The loop stops after `trials` updates, when a trial's max error falls by less than `tol`
//! (relative) or rises ([`StopReason`]), or when a trial diverges; the result holds every
//! trial's error and the input of the best trial on the grid.
//!
//! ```
//! use stinv::learn::{LearnOptions, Learning};
//! use stinv::inversion::NoObserver;
//! use stinv::Config;
//!
//! let cfg = Config::from_toml_str(r#"
//!     [system]
//!     kind = "cart-pole"
//!     [plant]
//!     parameters = { m_p = 0.12 }
//!     [trajectory]
//!     kind = "septic"
//!     t0 = 1.0
//!     tf = 2.5
//!     height = 0.5
//! "#)?;
//! let options = LearnOptions { trials: 3, ..LearnOptions::default() };
//! let result = Learning::from_config(&cfg, options)?.run(&mut NoObserver)?;
//! assert!(result.trials[1].max_abs_error < result.trials[0].max_abs_error);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#[cfg(feature = "frontend")]
mod error;
#[cfg(feature = "frontend")]
mod ilc;
mod trial;

#[cfg(feature = "frontend")]
pub use error::LearnError;
#[cfg(feature = "frontend")]
pub use ilc::{
    LearnOptions, LearnResult, Learning, LinearisationKind, StopReason, TrialError, MAX_TRIALS,
    TRAJECTORY_STEP,
};
pub use trial::{
    rest_linearisation, run_trial, Applied, Corrected, Correction, FeedforwardUndefined,
    Linearisation, TrialRecord,
};
