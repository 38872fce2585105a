//! Tick labels: plain decimals, or a mantissa with one common exponent.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::Ranged;

/// How the tick labels of one axis are written: plain decimals, or a mantissa with one common
/// exponent (e.g. `-1.5e-3`, `0`, `1.5e-3`) when the values are tiny or huge.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TickFormat {
    pub(crate) exponent: Option<i32>,
    pub(crate) decimals: usize,
    /// Tick spacing; values below a millionth of it are written as `0`.
    pub(crate) step: f64,
}

impl TickFormat {
    /// Format for the ticks plotters places on `range` with at most `max_ticks` labels.
    pub(crate) fn new(range: (f64, f64), max_ticks: usize) -> Self {
        let coord: RangedCoordf64 = (range.0..range.1).into();
        let ticks = coord.key_points(max_ticks);
        let step = ticks
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min);
        let step = if step.is_finite() {
            step
        } else {
            (range.1 - range.0).abs().max(f64::MIN_POSITIVE)
        };
        let mag = ticks
            .iter()
            .chain([range.0, range.1].iter())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        let e_step = step.log10().floor() as i32;
        if mag > 0.0 {
            let e_mag = mag.log10().floor() as i32;
            if !(-2..5).contains(&e_mag) {
                return Self {
                    exponent: Some(e_mag),
                    decimals: (e_mag - e_step).clamp(1, 6) as usize,
                    step,
                };
            }
        }
        Self {
            exponent: None,
            decimals: (-e_step).clamp(0, 12) as usize,
            step,
        }
    }

    pub(crate) fn format(&self, v: f64) -> String {
        if v.abs() < self.step * 1e-6 {
            return "0".into();
        }
        let d = self.decimals;
        match self.exponent {
            Some(e) => format!("{:.d$}e{e}", v / 10f64.powi(e)),
            None => format!("{v:.d$}"),
        }
    }
}
