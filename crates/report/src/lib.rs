//! Reports of stinv: the paper's tables and figures, and `reproduce`, which runs the whole
//! paper (Table 2, both inversions, the four controllers, Figures 2 and 3) and writes the files.
//!
//! Presentation only: every number comes from the `stinv` core. Modules: [`rows`] (the data
//! of the tables), [`tables`] (Markdown), [`figures`] (plotters), and `reproduce`.

pub mod figures;
mod reproduce;
pub mod rows;
pub mod tables;

pub use reproduce::{reproduce, ReproduceError, ReproduceOptions, ReproduceSummary};
pub use rows::{ControllerRow, InversionRow};
