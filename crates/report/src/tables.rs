//! Markdown tables.

use stinv::zero_dynamics::ZeroDynamicsSummary;

use crate::rows::{ControllerRow, InversionRow};

/// Table 2: the eigenvalues of the linearised zero dynamics, one pair per row, with the
/// paper's printed values beside them.
pub fn table2(zd: &ZeroDynamicsSummary) -> String {
    let paper = [
        (-9.91, 27.47),
        (-1.41, 22.82),
        (-1.40, 22.76),
        (6.12, 29.84),
    ];
    let mut s = String::new();
    s.push_str(&format!(
        "Eigenvalues of the zero dynamics at y = {} ({} model), relative degree {}\n\n",
        zd.at,
        zd.variant.as_deref().unwrap_or("-"),
        zd.relative_degree
    ));
    s.push_str("| eigenvalue (computed) | part | Table 2 (paper) |\n|---|---|---|\n");
    for e in zd.eigenvalues.iter().filter(|e| e.im >= 0.0) {
        let part = if e.re < 0.0 { "stable" } else { "unstable" };
        let printed = paper
            .iter()
            .find(|p| (p.0 - e.re).abs() < 0.006 && (p.1 - e.im.abs()).abs() < 0.006)
            .map(|p| format!("{:.2} ± j{:.2}", p.0, p.1))
            .unwrap_or_else(|| "—".to_string());
        s.push_str(&format!(
            "| {:.2} ± j{:.2} | {} | {} |\n",
            e.re,
            e.im.abs(),
            part,
            printed
        ));
    }
    s.push_str(&format!(
        "\n{} stable, {} unstable; cond(T) = {:.3e}\n",
        zd.stable, zd.unstable, zd.condition_number
    ));
    s
}

/// The inversion summary, one row per method.
pub fn inversions(rows: &[InversionRow]) -> String {
    let mut s = String::from(
        "| method | iterations | termination | replay max error (rad) | u_max (N m) | rhs evaluations | time (ms) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {:.3e} | {:.4} | {} | {:.1} |\n",
            r.method,
            r.iterations,
            r.termination,
            r.replay_max_error,
            r.u_max,
            r.rhs_evals,
            r.milliseconds
        ));
    }
    s
}

/// The controller comparison.
pub fn comparison(rows: &[ControllerRow]) -> String {
    let mut s = String::from(
        "| controller | max abs error (rad) | rms error (rad) | final abs error (rad) | u_max (N m) | max internal | diverged |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let m = &r.metrics;
        let div = match m.diverged_at {
            Some(t) => format!("yes, at t = {t:.3} s (errors up to then)"),
            None => "no".to_string(),
        };
        s.push_str(&format!(
            "| {} | {:.3e} | {:.3e} | {:.3e} | {:.3} | {:.3e} | {} |\n",
            r.controller,
            m.max_abs_error,
            m.rms_error,
            m.final_abs_error,
            m.u_max,
            m.max_internal,
            div
        ));
    }
    s
}
