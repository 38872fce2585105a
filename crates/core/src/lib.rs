//! # stinv: stable inversion for output tracking of nonlinear non-minimum-phase systems
//!
//! The library behind the `stinv` command and the `stinv` Python package. Give it a plant and a
//! desired output `y_d(t)`; it returns the bounded (non-causal) input `u_d` and desired state
//! that produce `y_d` exactly, for plants whose zero dynamics are unstable (non-minimum phase),
//! where classical inversion blows up. It started from H. Zhao and D. Chen, *Tip trajectory
//! tracking of a flexible-joint robot using stable inversion*: the paper's robot, its Table 2,
//! the iteration of steps 1-6, an exact stable inverse and the closed loop (25) are one instance
//! of the general machinery.
//!
//! The layout follows the architecture, each layer with its own error type:
//!
//! * [`system`]: the [`Plant`](system::Plant) and [`NormalForm`](system::NormalForm) traits,
//!   written once over any scalar (exact Jacobians by automatic differentiation), of any
//!   relative degree and any dimension (static or known at run time);
//! * [`plants`]: the classes users bring and the instances shipped: mechanical plants
//!   `M(q) q'' + f(q, q') = B(q) u` ([`Mechanical`](plants::Mechanical)) with the paper's robot
//!   ([`plants::robot`]) and the cart-pole ([`plants::cartpole`]);
//! * [`reference`](mod@reference): desired outputs of any order ([`Reference`](reference::Reference)): the
//!   paper's trajectory, rest-to-rest polynomials of any smoothness, closures;
//! * [`inversion`]: the stable inverse by the paper's iteration or exactly, for every `t`
//!   (tails outside the window), with the window sized from the zero dynamics;
//! * [`simulate`]: the closed loop for any plant, feedforward from any inverse and the user's
//!   feedback;
//! * [`integrate`]: Dormand-Prince 5(4) and 8(5,3) with dense output, and RODAS4;
//! * [`linalg`]: small solves, the stable/unstable split, LQR;
//! * [`zero_dynamics`], [`config`] (the TOML file), [`scenario`] (a configuration's systems and
//!   closed loops), [`sweep`] (many plant variants in parallel: grids, Monte Carlo);
//! * [`system::DynSystem`] and [`system::DynInverse`]: any plant and its inverse, type-erased
//!   (`Arc<dyn DynSystem>`), for code that chooses the plant at run time;
//! * [`prelude`]: the names most programs need, and [`invert`] / [`Inversion`] for a first
//!   inverse with the default options.
//!
//! # Example: a mechanical plant in one file
//!
//! A user describes a mechanical plant by its mass matrix, forces, input direction and output
//! row, generic over the scalar; the normal form, the zero dynamics and the inverse follow. The
//! cart-pole (shipped as [`plants::CartPole`]), moving the cart by 0.5 m over `[1, 2.5]` s:
//!
//! ```
//! use stinv::integrate::{Const, OMatrix, OVector, U2};
//! use stinv::inversion::{invert, InversionOptions, NoObserver};
//! use stinv::plants::{Mechanical, MechanicalPlant};
//! use stinv::reference::{Reference, RestToRest};
//! use stinv::system::{NormalForm, Scalar};
//!
//! /// Cart (1 kg), pole (0.1 kg point mass on a massless 0.5 m rod), angle from upright.
//! #[derive(Clone)]
//! struct CartPole;
//!
//! impl Mechanical for CartPole {
//!     type Dof = U2;
//!     type Error = std::convert::Infallible;
//!     fn dof(&self) -> U2 { Const }
//!     fn mass<T: Scalar>(&self, q: &OVector<T, U2>) -> Result<OMatrix<T, U2, U2>, Self::Error> {
//!         let off = q[1].cos() * 0.05;
//!         Ok(OMatrix::<T, U2, U2>::new(T::from(1.1), off, off, T::from(0.025)))
//!     }
//!     fn forces<T: Scalar>(&self, q: &OVector<T, U2>, dq: &OVector<T, U2>) -> Result<OVector<T, U2>, Self::Error> {
//!         let s = q[1].sin();
//!         Ok(OVector::<T, U2>::new(-(s * dq[1] * dq[1]) * 0.05, -s * (0.05 * 9.81)))
//!     }
//!     fn input<T: Scalar>(&self, _q: &OVector<T, U2>) -> Result<OVector<T, U2>, Self::Error> {
//!         Ok(OVector::<T, U2>::new(T::from(1.0), T::from(0.0)))
//!     }
//!     fn output(&self) -> OVector<f64, U2> { OVector::<f64, U2>::new(1.0, 0.0) }
//! }
//!
//! let plant = MechanicalPlant::new(CartPole)?;
//! let zeros = plant.linearisation(0.0)?; // theta'' = (g / l) theta: a saddle at +-sqrt(g / l)
//! assert!((zeros[(1, 0)] - 9.81 / 0.5).abs() < 1e-12);
//!
//! let move_cart = RestToRest::septic(1.0, 2.5, 0.0, 0.5)?;
//! let inv = invert(&plant, &move_cart, &InversionOptions::default(), &mut NoObserver)?;
//! let p = inv.eval(0.5)?; // before the move: the pole already leans (pre-actuation)
//! assert!(p.u.abs() > 1e-3 && (p.x[0] - move_cart.y(0.5)).abs() < 1e-12);
//! let end = inv.eval(20.0)?; // long after: at rest at x = 0.5 (the tail)
//! assert!((end.x[0] - 0.5).abs() < 1e-12 && end.x[1].abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Example: the paper's case
//!
//! ```
//! use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
//! use stinv::plants::robot::{PdGains, Robot};
//! use stinv::reference::{PaperTrajectory, Reference};
//! use stinv::simulate::{simulate, SimOptions, Tracking};
//!
//! let robot = Robot::default().plant(); // Table 1, equation (4) as printed
//! let traj = PaperTrajectory::default(); // section 4
//! let opts = InversionOptions::paper_window(Method::Exact); // the paper's window [0, 3] s
//! let inv = invert(&robot, &traj, &opts, &mut NoObserver)?;
//! assert!(inv.replay_max_error.unwrap() < 1e-9);
//! let p = inv.eval(1.5)?; // desired state p.x and nominal input p.u at t = 1.5 s
//! assert!((p.x[2] - p.x[4] - traj.y(1.5)).abs() < 1e-12);
//!
//! // The closed loop (25) from t = 0.5 s at rest (Figure 2).
//! let mut law = Tracking::new(inv, PdGains::default());
//! let run = simulate(&robot, &mut law, &SimOptions::default())?;
//! assert!(run.metrics.max_abs_error < 1e-2);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(missing_docs)]

#[macro_use]
pub mod names;
#[cfg(feature = "frontend")]
pub mod config;
pub mod diagnostic;
pub mod display;
pub mod expr;
pub mod integrate;
pub mod inversion;
pub mod learn;
pub mod linalg;
pub mod plants;
pub mod prelude;
pub mod preview;
pub mod reference;
#[cfg(feature = "frontend")]
pub mod scenario;
pub mod simulate;
#[cfg(feature = "frontend")]
pub mod sweep;
pub mod system;
pub mod zero_dynamics;

#[cfg(feature = "frontend")]
pub use config::Config;
pub use inversion::{InversionOptions, Method, StableInverse};
/// nalgebra, the crate's vector and matrix types, as this crate uses it (a user's plant needs
/// no direct dependency on it).
pub use nalgebra;

use nalgebra::allocator::Allocator;
use nalgebra::DefaultAllocator;

/// The stable inverse of `reference` for `plant` with the default options
/// ([`InversionOptions::default`]: the exact method, the window sized from the zero dynamics);
/// [`Inversion`] for other options or an observer, [`inversion::invert`] for the full call.
///
/// # Errors
/// As [`inversion::invert`].
pub fn invert<S, R>(
    plant: &S,
    reference: &R,
) -> Result<StableInverse<S, R>, inversion::InversionError>
where
    S: system::NormalForm + Clone,
    R: reference::Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    Inversion::new(plant, reference).run()
}

/// A stable inversion to be run: the plant, the reference, options and an observer, set one by
/// one ([`invert`] with the defaults).
pub struct Inversion<'a, S, R> {
    plant: &'a S,
    reference: &'a R,
    options: InversionOptions,
    observer: Option<&'a mut dyn inversion::Observer>,
}

impl<'a, S, R> Inversion<'a, S, R>
where
    S: system::NormalForm + Clone,
    R: reference::Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    /// The inversion of `reference` for `plant` with the default options and no observer.
    pub fn new(plant: &'a S, reference: &'a R) -> Self {
        Self {
            plant,
            reference,
            options: InversionOptions::default(),
            observer: None,
        }
    }

    /// All options at once.
    pub fn options(mut self, options: InversionOptions) -> Self {
        self.options = options;
        self
    }

    /// The method (`Exact`, `Paper` or `Spectral`).
    pub fn method(mut self, method: Method) -> Self {
        self.options.method = method;
        self
    }

    /// A fixed window `[a, b]` instead of the one sized from the zero dynamics.
    pub fn window(mut self, a: f64, b: f64) -> Self {
        self.options.window = Some([a, b]);
        self
    }

    /// The relative tolerance.
    pub fn rtol(mut self, rtol: f64) -> Self {
        self.options.rtol = rtol;
        self
    }

    /// Report each iteration to `observer` (which may stop it).
    pub fn observer(mut self, observer: &'a mut dyn inversion::Observer) -> Self {
        self.observer = Some(observer);
        self
    }

    /// Solve.
    ///
    /// # Errors
    /// As [`inversion::invert`] (invalid options among them).
    pub fn run(self) -> Result<StableInverse<S, R>, inversion::InversionError> {
        let mut none = inversion::NoObserver;
        let observer: &mut dyn inversion::Observer = match self.observer {
            Some(o) => o,
            None => &mut none,
        };
        inversion::invert(self.plant, self.reference, &self.options, observer)
    }
}
