//! One module per subcommand.

pub mod eig;
pub mod invert;
pub mod reproduce;
pub mod simulate;
