//! `stinv invert`, `stinv eig` and `stinv simulate` for a plant with several inputs and
//! outputs (the core's [`MimoScenario`]): the CSV, the summary and the zeros table.

use std::path::Path;

use anyhow::Context;
use stinv::scenario::MimoScenario;

use super::format::show;
use crate::common::{print_json, write_atomically};

/// The inverse of `sc` as CSV (`t`, the inputs, the outputs, the state) on the grid `k dt`
/// over `range` (default: the window), and its summary.
pub fn invert(
    sc: &MimoScenario,
    dt: f64,
    range: Option<[f64; 2]>,
    out: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    let inverse = sc.invert().context("stable inversion failed")?;
    let seconds = start.elapsed().as_secs_f64();
    let summary = inverse.report(sc)?;
    if let Some(path) = out {
        let s = inverse.sample(dt, range)?;
        let header: Vec<String> = std::iter::once("t".to_string())
            .chain(summary.input_names.iter().cloned())
            .chain(summary.output_names.iter().cloned())
            .chain(sc.state_names())
            .collect();
        write_atomically(path, |f| {
            writeln!(f, "{}", header.join(","))?;
            for (k, t) in s.t.iter().enumerate() {
                write!(f, "{t}")?;
                for m in [&s.u, &s.y, &s.x] {
                    for v in m.row(k).iter() {
                        write!(f, ",{v:.17e}")?;
                    }
                }
                writeln!(f)?;
            }
            Ok(())
        })?;
    }
    if json {
        let mut value = serde_json::to_value(&summary)?;
        value["seconds"] = serde_json::json!(seconds);
        return print_json(&value);
    }
    outln!(
        "system            {} with {} inputs and outputs{}",
        summary.system,
        summary.inputs,
        summary
            .dt
            .map(|dt| format!(" (discrete, dt = {dt} s)"))
            .unwrap_or_default()
    );
    outln!(
        "method            {}",
        match summary.method {
            "modal" => "modal (exponential convolution)",
            "recursion" => "exact recursions (discrete)",
            _ => "exact (Chebyshev collocation, Newton's method)",
        }
    );
    outln!("relative degrees  {:?}", summary.relative_degrees);
    outln!(
        "window            [{}, {}] s",
        summary.t_start,
        summary.t_end
    );
    if let Some(note) = &summary.note {
        outln!("note              {note}");
    }
    if summary.method == "collocation" {
        outln!(
            "iterations        {} (Newton), {} pieces, residual {:.1e}",
            summary.iterations,
            summary.pieces,
            summary.residual
        );
    }
    let peaks: Vec<String> = summary
        .input_names
        .iter()
        .zip(&summary.u_max)
        .map(|(name, v)| format!("{name} {v:.4}"))
        .collect();
    outln!("u_max             {}", peaks.join(", "));
    outln!("work              {:.1} ms", seconds * 1e3);
    if let Some(path) = out {
        outln!("wrote             {}", path.display());
    }
    Ok(())
}

/// The relative degrees, the decoupling matrix's condition and the zeros of `sc`.
pub fn eig(sc: &MimoScenario, json: bool) -> anyhow::Result<()> {
    let s = sc.structure()?;
    if json {
        return print_json(&s);
    }
    let discrete = s.dt.is_some();
    if s.system == "linear" {
        outln!(
            "Transmission zeros of the linear plant with {} inputs and outputs{}",
            s.inputs,
            s.dt.map(|dt| format!(" (discrete, dt = {dt} s)"))
                .unwrap_or_default()
        );
    } else {
        outln!(
            "Zero dynamics of the mechanical plant with {} inputs and outputs at y = {:?}",
            s.inputs,
            s.at
        );
    }
    outln!(
        "relative degrees {:?}  (decoupling matrix condition number {:.3e})",
        s.relative_degrees,
        s.decoupling_condition
    );
    outln!();
    outln!("  {:>3}  {:>24}  {:<8}", "#", "zero", "part");
    for (i, z) in s.zeros.iter().enumerate() {
        let stable = if discrete {
            z.re.hypot(z.im) < 1.0
        } else {
            z.re < 0.0
        };
        outln!(
            "  {:>3}  {:>24}  {:<8}",
            i + 1,
            show(z),
            if stable { "stable" } else { "unstable" }
        );
    }
    outln!();
    outln!("{} stable, {} unstable", s.stable, s.unstable);
    if !s.poles.is_empty() {
        let poles: Vec<String> = s.poles.iter().map(show).collect();
        outln!("poles: {}", poles.join(", "));
    }
    Ok(())
}

/// The closed loop `u = u_d + K (x_d - x)` of `sc`: the CSV (`t`, the outputs `y_i`, the
/// desired outputs `y_d_i`, the inputs by name, the states) and the summary per output and
/// input.
pub fn simulate(sc: &MimoScenario, out: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    let run = sc.simulate().context("closed-loop simulation failed")?;
    let seconds = start.elapsed().as_secs_f64();
    let summary = run.report(sc);
    let sim = &run.sim;
    if let Some(path) = out {
        // The outputs as y_i, y_d_i (a mechanical plant's output expressions may be state
        // names), the inputs by their names.
        let m = summary.inputs;
        let header: Vec<String> = std::iter::once("t".to_string())
            .chain((0..m).map(|i| format!("y_{i}")))
            .chain((0..m).map(|i| format!("y_d_{i}")))
            .chain(summary.input_names.iter().cloned())
            .chain(sim.state_names.iter().cloned())
            .collect();
        write_atomically(path, |f| {
            writeln!(f, "{}", header.join(","))?;
            for (k, t) in sim.t.iter().enumerate() {
                write!(f, "{t}")?;
                for m in [&sim.y, &sim.yd, &sim.u, &sim.x] {
                    for v in m.row(k).iter() {
                        write!(f, ",{v:.17e}")?;
                    }
                }
                writeln!(f)?;
            }
            Ok(())
        })?;
    }
    if json {
        let mut value = serde_json::to_value(&summary)?;
        value["seconds"] = serde_json::json!(seconds);
        return print_json(&value);
    }
    outln!(
        "system            {} with {} inputs and outputs",
        summary.system,
        summary.inputs
    );
    outln!(
        "controller        {} (u = u_d + K (x_d - x), K {})",
        summary.controller,
        if summary.feedback == "lqr" {
            "by LQR at rest"
        } else {
            "as given"
        }
    );
    outln!(
        "integrator        {} (rtol {:e}, atol {:e})",
        summary.integrator,
        summary.rtol,
        summary.atol
    );
    outln!(
        "span              [{}, {}] s",
        summary.t_start,
        summary.t_end
    );
    let m = &summary.metrics;
    for (i, name) in summary.output_names.iter().enumerate() {
        outln!(
            "output {name:<10} max |e| {:.3e}, rms {:.3e}, final {:.3e}",
            m.max_abs_error[i],
            m.rms_error[i],
            m.final_abs_error[i]
        );
    }
    let peaks: Vec<String> = summary
        .input_names
        .iter()
        .zip(&m.u_max)
        .map(|(name, v)| format!("{name} {v:.4}"))
        .collect();
    outln!("u_max             {}", peaks.join(", "));
    match m.diverged_at {
        Some(t) => outln!("diverged          yes, at t = {t:.4} s"),
        None => outln!("diverged          no"),
    }
    outln!(
        "work              {} rhs evaluations, {} steps, {:.1} ms",
        summary.rhs_evals,
        summary.steps,
        seconds * 1e3
    );
    if let Some(path) = out {
        outln!("wrote             {}", path.display());
    }
    Ok(())
}
