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
//! * [`integrate`]: Dormand-Prince 5(4) with dense output ([`integrate::IntegrateError`]);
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
