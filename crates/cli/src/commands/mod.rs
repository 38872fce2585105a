//! One module per subcommand.

pub mod discrete;
pub mod eig;
pub mod format;
pub mod invert;
pub mod learn;
pub mod mimo;
pub mod reproduce;
pub mod simulate;
pub mod stream;
pub mod sweep;
