//! `stinv eig`: Table 2.

use clap::Args;
use stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL;
use stinv::zero_dynamics::ZeroDynamics;

use crate::common::{print_json, ModelArgs};

/// Arguments of `stinv eig`.
#[derive(Debug, Args)]
pub struct EigArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Linearise at the equilibrium of this constant output y (rad); 0 is the paper's origin.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    at: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Run `stinv eig`.
pub fn run(args: &EigArgs) -> anyhow::Result<()> {
    let cfg = args.model.load()?;
    let robot = cfg.robot()?;
    let zd = ZeroDynamics::new(&robot, args.at, DEFAULT_HYPERBOLICITY_TOL)?;
    let s = zd.summary();
    if args.json {
        return print_json(&s);
    }
    outln!(
        "Zero dynamics at y = {} ({} model)\nrelative degree {}  (d y''/du = {:.6} = 1/I_p)",
        s.at,
        s.variant,
        s.relative_degree,
        s.decoupling
    );
    outln!();
    outln!("  {:>3}  {:>10}  {:>10}  {:<8}", "#", "Re", "Im", "part");
    for (i, e) in s.eigenvalues.iter().enumerate() {
        let part = if e.re < 0.0 { "stable" } else { "unstable" };
        outln!(
            "  {:>3}  {:>10.2}  {:>10.2}  {:<8}",
            i + 1,
            e.re,
            e.im,
            part
        );
    }
    outln!();
    outln!(
        "{} stable, {} unstable; cond(T) = {:.3e}, block residual = {:.1e}",
        s.stable,
        s.unstable,
        s.condition_number,
        s.block_residual
    );
    Ok(())
}
