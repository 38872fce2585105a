//! The subcommands on a discrete linear plant (`[system] kind = "linear"` with `dt`): the
//! core's [`DiscreteScenario`] does the work, this module prints and writes.

use std::path::Path;

use stinv::plants::linear::count_rest_poles;
use stinv::scenario::{DiscreteReport, DiscreteRun, DiscreteScenario};

use stinv_report::figures::{write_figure_with_units, TrackingFigure, Units};

use super::format::{cancellation_lines, fixed_or_exp, rest_poles_line, show};
use crate::common::{print_json, write_atomically};

/// `stinv eig` for a discrete plant.
pub fn eig(sc: &DiscreteScenario, json: bool) -> anyhow::Result<()> {
    let s = sc.summary()?;
    if json {
        return print_json(&s);
    }
    outln!(
        "Discrete linear plant, dt = {} s: delay {} (C A^(d-1) B = {:.6e})",
        s.dt,
        s.delay,
        s.gain
    );
    outln!();
    outln!(
        "  {:>3}  {:>12}  {:>12}  {:>10}  {:<8}",
        "#",
        "Re",
        "Im",
        "|z|",
        "zero"
    );
    for (i, z) in s.zeros.iter().enumerate() {
        let r = z.re.hypot(z.im);
        let part = if r < 1.0 { "stable" } else { "unstable" };
        outln!(
            "  {:>3}  {:>12}  {:>12}  {:>10.6}  {:<8}",
            i + 1,
            fixed_or_exp(z.re),
            fixed_or_exp(z.im),
            r,
            part
        );
    }
    outln!();
    outln!(
        "{} stable, {} unstable zeros (split at |z| = 1)",
        s.stable_zeros,
        s.unstable_zeros
    );
    let poles: Vec<String> = s.poles.iter().map(show).collect();
    outln!("poles: {}", poles.join(", "));
    let at_one = count_rest_poles(&s.poles, true);
    match (rest_poles_line(at_one, true), s.dc_gain) {
        (Some(line), _) => outln!("{line}"),
        (None, Some(g)) => outln!("static gain G(1) = {g:.6e}"),
        (None, None) => outln!("static gain G(1): infinite"),
    }
    for line in cancellation_lines(&s.cancellations, true) {
        outln!("{line}");
    }
    Ok(())
}

/// The CSV of a discrete inverse: `t, y_d`, the desired states, `u_d`, and each baseline's
/// input (empty after it diverged).
fn write_inverse_csv(report: &DiscreteReport, path: &Path) -> anyhow::Result<()> {
    let inv = &report.inverse;
    let names: Vec<String> = (0..inv.plant().state_space().n())
        .map(|i| format!("x{i}"))
        .collect();
    let baselines = &report.results[1..];
    write_atomically(path, |f| {
        write!(f, "k,t,y_d,{},u_d", names.join(","))?;
        for b in baselines {
            write!(f, ",u_{}", b.name)?;
        }
        writeln!(f)?;
        let [k0, _] = report.range;
        for (i, u) in report.u.iter().enumerate() {
            let k = k0 + i as i64;
            let p = inv.at(k);
            write!(f, "{k},{},{:.17e}", p.t, p.y)?;
            for v in p.x.iter() {
                write!(f, ",{v:.17e}")?;
            }
            write!(f, ",{u:.17e}")?;
            for b in baselines {
                match b.u.get(i) {
                    Some(v) => write!(f, ",{v:.17e}")?,
                    None => write!(f, ",")?,
                }
            }
            writeln!(f)?;
        }
        Ok(())
    })
}

/// `stinv invert` for a discrete plant.
pub fn invert(
    sc: &DiscreteScenario,
    out: Option<&Path>,
    figures: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let start = std::time::Instant::now();
    let report = sc.invert()?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(path) = out {
        write_inverse_csv(&report, path)?;
    }
    let mut drawn = Vec::new();
    if let Some(dir) = figures {
        let dt = sc.plant.dt();
        let [k0, _] = report.range;
        let t: Vec<f64> = (0..report.u.len())
            .map(|i| (k0 + i as i64) as f64 * dt)
            .collect();
        for r in &report.results {
            let n = r.y.len();
            if n < 2 {
                continue;
            }
            let yd: Vec<f64> = (0..n).map(|i| report.inverse.y(k0 + i as i64)).collect();
            let title = format!(
                "{}: y through the plant, max |y - y_d| = {:.2e}",
                r.name, r.max_error
            );
            let fig = TrackingFigure {
                title: &title,
                t: &t[..n],
                y: &r.y,
                yd: &yd,
                u: &r.u,
                u_d: Some((&t, &report.u)),
            };
            drawn.extend(write_figure_with_units(dir, &r.name, &fig, &Units::NONE)?);
        }
    }
    let dt = sc.plant.dt();
    let [k0, k1] = report.range;
    if json {
        return print_json(&serde_json::json!({
            "system": "linear",
            "dt": dt,
            "delay": sc.plant.delay(),
            "range": [k0 as f64 * dt, k1 as f64 * dt],
            "samples": report.u.len(),
            "results": report.results,
            "unavailable": report.unavailable,
            "seconds": seconds,
        }));
    }
    outln!(
        "system            linear, discrete (dt = {dt} s, delay {})",
        sc.plant.delay()
    );
    outln!(
        "range             k = {k0} .. {k1}  ([{}, {}] s, {} samples)",
        k0 as f64 * dt,
        k1 as f64 * dt,
        report.u.len()
    );
    outln!();
    outln!(
        "  {:<17} {:>12} {:>12} {:>12}  diverged",
        "feedforward",
        "max |e|",
        "rms e",
        "u_max"
    );
    for r in &report.results {
        outln!(
            "  {:<17} {:>12.3e} {:>12.3e} {:>12.4e}  {}",
            r.name,
            r.max_error,
            r.rms_error,
            r.u_max,
            r.diverged_at
                .map(|t| format!("at t = {t:.4} s"))
                .unwrap_or_else(|| "no".into())
        );
    }
    for u in &report.unavailable {
        outln!("  {:<17} not available: {}", u.name, u.reason);
    }
    // Each distinct note once (the unstable plant's is on every row).
    let mut notes: Vec<&str> = Vec::new();
    for mut note in report.results.iter().filter_map(|r| r.note.as_deref()) {
        // ptc's note on an unstable plant starts with the plant's note.
        if let Some(rest) = notes
            .iter()
            .find_map(|n| note.strip_prefix(n).and_then(|r| r.strip_prefix(". ")))
        {
            note = rest;
        }
        if !notes.contains(&note) {
            notes.push(note);
        }
    }
    if !notes.is_empty() {
        outln!();
    }
    for note in notes {
        outln!("note              {note}");
    }
    outln!();
    outln!("work              {:.2} ms", seconds * 1e3);
    if let Some(path) = out {
        outln!("wrote             {}", path.display());
    }
    for p in drawn {
        outln!("wrote             {}", p.display());
    }
    Ok(())
}

fn write_run_csv(run: &DiscreteRun, n: usize, path: &Path) -> anyhow::Result<()> {
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    write_atomically(path, |f| {
        writeln!(f, "t,y,y_d,u,{}", names.join(","))?;
        for k in 0..run.t.len() {
            write!(
                f,
                "{},{:.17e},{:.17e},{:.17e}",
                run.t[k], run.y[k], run.yd[k], run.u[k]
            )?;
            for v in &run.x[k] {
                write!(f, ",{v:.17e}")?;
            }
            writeln!(f)?;
        }
        Ok(())
    })
}

/// `stinv simulate` for a discrete plant.
pub fn simulate(
    sc: &DiscreteScenario,
    out: Option<&Path>,
    figures: Option<&Path>,
    json: bool,
) -> anyhow::Result<()> {
    let run = sc.simulate()?;
    if let Some(path) = out {
        write_run_csv(&run, sc.plant.state_space().n(), path)?;
    }
    if let Some(dir) = figures {
        if run.t.len() >= 2 {
            let title = format!("{} on the discrete plant", run.controller);
            let fig = TrackingFigure {
                title: &title,
                t: &run.t,
                y: &run.y,
                yd: &run.yd,
                u: &run.u,
                u_d: None,
            };
            for p in write_figure_with_units(dir, &run.controller, &fig, &Units::NONE)? {
                outln!("wrote             {}", p.display());
            }
        }
    }
    let span = [
        run.t.first().copied().unwrap_or(f64::NAN),
        run.t.last().copied().unwrap_or(f64::NAN),
    ];
    if json {
        return print_json(&serde_json::json!({
            "system": "linear",
            "controller": run.controller,
            "dt": sc.plant.dt(),
            "t_start": span[0],
            "t_end": span[1],
            "max_abs_error": run.max_error,
            "rms_error": run.rms_error,
            "u_max": run.u_max,
            "diverged_at": run.diverged_at,
        }));
    }
    outln!(
        "system            linear, discrete (dt = {} s)",
        sc.plant.dt()
    );
    outln!("controller        {}", run.controller);
    outln!("span              [{}, {}] s", span[0], span[1]);
    outln!("max |y - y_d|     {:.3e}", run.max_error);
    outln!("rms error         {:.3e}", run.rms_error);
    outln!("u_max             {:.4}", run.u_max);
    match run.diverged_at {
        Some(t) => outln!("diverged          yes, at t = {t:.4} s"),
        None => outln!("diverged          no"),
    }
    if let Some(path) = out {
        outln!("wrote             {}", path.display());
    }
    Ok(())
}
