//! Other systems in normal form, beside the robot: test systems with independently known
//! stable inverses, and examples of implementing [`crate::system::NormalForm`].

mod linear;

pub use linear::LinearNmp;
