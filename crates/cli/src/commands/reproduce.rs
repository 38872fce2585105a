//! `stinv reproduce`: the paper's results end to end.

use std::path::PathBuf;

use clap::Args;
use stinv_report::{reproduce, tables, ReproduceOptions};

use crate::common::ModelArgs;

/// Arguments of `stinv reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Directory for table2.md, inversion.md, comparison.md, figure2/3 (.png, .svg), summary.json.
    #[arg(long, default_value = "stinv-out", value_name = "DIR")]
    out_dir: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
}

/// Run `stinv reproduce`.
pub fn run(args: &ReproduceArgs) -> anyhow::Result<()> {
    let config = args.model.load()?;
    let summary = reproduce(
        &args.out_dir,
        &ReproduceOptions {
            config,
            no_figures: args.no_figures,
        },
    )?;
    outln!("# Table 2\n\n{}", tables::table2(&summary.zero_dynamics));
    outln!(
        "# Stable inversion\n\n{}",
        tables::inversions(&summary.inversions)
    );
    outln!(
        "# Closed loop from t = {} s (Figures 2 and 3)\n\n{}",
        args.model.load()?.simulation.t_start.unwrap_or(0.5),
        tables::comparison(&summary.controllers)
    );
    outln!(
        "Stable inversion started at the window start instead: max |y - y_d| = {:.3e} rad\n",
        summary.stable_inversion_from_t0.max_abs_error
    );
    outln!("Wrote:");
    for f in &summary.files {
        outln!("  {}", f.display());
    }
    Ok(())
}
