//! # stinv: stable inversion for output tracking of nonlinear non-minimum-phase systems
//!
//! The library behind the `stinv` command and the `stinv` Python package. It implements
//! H. Zhao and D. Chen, *Tip trajectory tracking of a flexible-joint robot using stable
//! inversion*: the five-degree-of-freedom model (4) with Table 1, its normal form (11)-(16),
//! the zero dynamics (18) and their splitting (23)-(24), the paper's iterative solution of the
//! boundary value problem (19)-(20), an exact stable inverse, and the closed loop (25).
//!
//! Layers, each with its own error type:
//! * [`model`]: parameters, forward dynamics, coordinate change, inverse map ([`model::ModelError`]);
//! * [`linalg`]: small generic solves and the stable/unstable split ([`linalg::SplitError`]);
//! * [`integrate`]: Dormand-Prince 5(4) and 8(5,3) with dense output, and the Rosenbrock method
//!   RODAS4 for stiff problems ([`integrate::IntegrateError`]);
//! * [`inversion`]: the paper's iteration and the exact stable inverse
//!   ([`inversion::InversionError`]), generic over [`system::NormalForm`];
//! * [`simulate`]: the closed loop (25) and the comparison controllers
//!   ([`simulate::SimulationError`]);
//! * [`zero_dynamics`], [`config`], [`trajectory`], [`systems`] (a linear test system).
//!
//! # Example
//!
//! ```
//! use stinv::inversion::{invert, InversionOptions, NoObserver};
//! use stinv::simulate::{simulate, PdGains, SimOptions, StableInversionControl};
//! use stinv::{Robot, Trajectory};
//!
//! let robot = Robot::default(); // Table 1, equation (4) as printed
//! let traj = Trajectory::paper(1.0, 2.0, 2.0)?; // section 4
//! let inv = invert::<_, 8, 10>(&robot, &traj, &InversionOptions::default(), &mut NoObserver)?;
//! assert!(inv.replay_max_error.unwrap() < 1e-9);
//! let p = inv.eval(1.5)?; // desired state p.x and nominal input p.u at t = 1.5 s
//! assert!((p.x[2] - p.x[4] - traj.eval(1.5).y).abs() < 1e-12);
//!
//! // The closed loop (25) from t = 0.5 s at rest (Figure 2).
//! let mut law = StableInversionControl::new(inv, PdGains::default());
//! let run = simulate(&robot, &mut law, &traj.breakpoints(), &SimOptions::default())?;
//! assert!(run.metrics.max_abs_error < 1e-2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

pub mod integrate;
pub mod linalg;
pub mod model;

pub use model::{Parameters, Robot, Variant};
pub mod inversion;
pub mod system;
pub mod systems;
pub mod trajectory;

pub use inversion::{invert, InversionOptions, Method, StableInverse};
pub use trajectory::Trajectory;
pub mod config;
pub mod zero_dynamics;

pub use config::Config;
pub mod simulate;
