//! One module per subcommand.

pub mod eig;
pub mod invert;
