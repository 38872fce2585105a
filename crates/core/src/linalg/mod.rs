//! Linear algebra: a small generic dense solver (used on dual numbers too) and the
//! stable/unstable splitting of a linearisation (eigendecomposition with faer).

pub mod small;
pub mod split;

pub use small::{solve_dense, Scalar};
pub use split::{Split, SplitError};
