//! Reports of stinv: the paper's tables and figures, and `reproduce`, which runs the whole
//! paper (Table 2, both inversions, the four controllers, Figures 2 and 3) and writes the files.
//!
//! Presentation only: every number comes from the `stinv` core.

pub mod figures;
mod reproduce;
pub mod tables;

pub use reproduce::{
    reproduce, ControllerRow, InversionRow, ReproduceError, ReproduceOptions, ReproduceSummary,
};
