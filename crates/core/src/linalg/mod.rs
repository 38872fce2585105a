//! Linear algebra: a small generic dense solver (used on dual numbers too), damped Newton's
//! method with dual-number Jacobians, and the stable/unstable splitting of a linearisation
//! (eigendecomposition with faer).

pub mod chebyshev;
pub mod lqr;
pub mod newton;
pub mod small;
pub mod split;

pub use lqr::{lqr, lqr_matrix, LqrError};
pub use newton::{Newton, NewtonError};
pub use small::{solve_dense, solve_in_place, solve_rows_in_place, Scalar};
pub use split::{Boundary, Split, SplitError};
