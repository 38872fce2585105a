//! The names most programs need, in one import: `use stinv::prelude::*;`.
//!
//! ```
//! use stinv::prelude::*;
//!
//! // The cart-pole moves its cart by 0.5 m over [1, 2.5] s: the pole leans before the move.
//! let plant = stinv::plants::CartPole::default().plant()?;
//! let reference = Trajectory::septic(1.0, 2.5, 0.0, 0.5)?;
//! let inv = stinv::invert(&plant, &reference)?; // default options
//! assert!(inv.eval(0.5)?.u.abs() > 1e-3);
//!
//! // Options and an observer through the builder.
//! let mut iterations = 0;
//! let inv = Inversion::new(&plant, &reference)
//!     .method(Method::Spectral)
//!     .observer(&mut |_: &IterationInfo| iterations += 1)
//!     .run()?;
//! assert!(inv.converged() && iterations > 0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use crate::inversion::{
    Integrator, InversionError, InversionOptions, InversionReport, IterationInfo, Method,
    NoObserver, Observer, StableInverse,
};
pub use crate::plants::{Mechanical, MechanicalPlant};
pub use crate::reference::{Reference, RestToRest, Trajectory};
pub use crate::simulate::{
    simulate, ControllerKind, FeedbackSpec, SimOptions, StateFeedback, Tracking,
};
pub use crate::system::{DynInverse, DynSystem, Jet, NormalForm, Plant, Scalar};
pub use crate::zero_dynamics::ZeroDynamics;
pub use crate::{invert, Inversion};
pub use nalgebra::{Const, DMatrix, DVector, Dyn, OMatrix, OVector, U1, U2, U3, U4, U5, U6};
