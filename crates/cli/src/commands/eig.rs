//! `stinv eig`: the zero dynamics (Table 2 for the robot), the poles and the relative degree.

use clap::Args;
use stinv::linalg::split::DEFAULT_HYPERBOLICITY_TOL;
use stinv::plants::linear::count_rest_poles;
use stinv::scenario::{system_from_config, Role};

use super::format::{cancellation_lines, fixed_or_exp, rest_poles_line, show};
use crate::common::{print_json, ModelArgs};

/// Arguments of `stinv eig`.
#[derive(Debug, Args)]
pub struct EigArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// Linearise at the equilibrium of this constant output y; 0 is the paper's origin.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    at: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Run `stinv eig`.
pub fn run(args: &EigArgs) -> anyhow::Result<()> {
    let cfg = args.model.load()?;
    if let Some(sc) = stinv::scenario::MimoScenario::from_config(&cfg)? {
        if args.at != 0.0 {
            anyhow::bail!("--at {} sets one output; a plant with several outputs is described at the rest where its references start", args.at);
        }
        return super::mimo::eig(&sc, args.json);
    }
    if let Some(sc) = stinv::scenario::DiscreteScenario::from_config(&cfg)? {
        return super::discrete::eig(&sc, args.json);
    }
    let system = system_from_config(&cfg, Role::Model)?;
    let s = system.zero_dynamics(args.at, DEFAULT_HYPERBOLICITY_TOL)?;
    if args.json {
        return print_json(&s);
    }
    let model = s
        .variant
        .as_ref()
        .map(|v| format!(", {v} model"))
        .unwrap_or_default();
    if s.system == "linear" {
        outln!(
            "Zeros of the linear plant (the zero-dynamics eigenvalues)\nrelative degree {}  (C A^(r-1) B = {:.6e})",
            s.relative_degree,
            s.decoupling
        );
    } else {
        outln!(
            "Zero dynamics of the {} at y = {}{model}\nrelative degree {}  (d y^({})/du = {:.6})",
            if s.system == "mechanical" {
                "mechanical plant"
            } else {
                s.system.as_str()
            },
            s.at,
            s.relative_degree,
            s.relative_degree,
            s.decoupling
        );
    }
    outln!();
    let linear = s.system == "linear";
    if linear {
        // A linear plant's zeros span decades (a damper at -2e5, a drift at 1e-7): six
        // significant figures, never a 0.00 for a small one.
        outln!("  {:>3}  {:>16}  {:>16}  {:<8}", "#", "Re", "Im", "part");
    } else {
        outln!("  {:>3}  {:>10}  {:>10}  {:<8}", "#", "Re", "Im", "part");
    }
    for (i, e) in s.eigenvalues.iter().enumerate() {
        let part = if e.re < 0.0 { "stable" } else { "unstable" };
        if linear {
            outln!(
                "  {:>3}  {:>16}  {:>16}  {:<8}",
                i + 1,
                fixed_or_exp(e.re),
                fixed_or_exp(e.im),
                part
            );
        } else {
            outln!(
                "  {:>3}  {:>10.2}  {:>10.2}  {:<8}",
                i + 1,
                e.re,
                e.im,
                part
            );
        }
    }
    outln!();
    outln!(
        "{} stable, {} unstable; cond(T) = {:.3e}, block residual = {:.1e}",
        s.stable,
        s.unstable,
        s.condition_number,
        s.block_residual
    );
    let poles: Vec<String> = s
        .poles
        .iter()
        .map(|p| {
            if linear {
                show(p)
            } else if p.im == 0.0 {
                format!("{:.4}", p.re)
            } else {
                format!("{:.4}{:+.4}j", p.re, p.im)
            }
        })
        .collect();
    let label = if linear {
        "poles"
    } else {
        "plant poles at rest"
    };
    outln!("{label}: {}", poles.join(", "));
    for line in cancellation_lines(&s.cancellations, linear) {
        outln!("{line}");
    }
    if linear {
        if let Some(line) = rest_poles_line(count_rest_poles(&s.poles, false), false) {
            outln!("{line}");
        }
        let linear = cfg.system.linear();
        if let Some(delay) = linear.and_then(|l| l.delay) {
            let order = linear
                .and_then(|l| l.pade_order)
                .unwrap_or(stinv::plants::linear::delay::DEFAULT_PADE_ORDER);
            outln!(
                "delay {delay} s as its Padé approximation of order {order}: {order} of the zeros (in the right half-plane) and {order} of the poles are the delay's"
            );
        }
    }
    Ok(())
}
