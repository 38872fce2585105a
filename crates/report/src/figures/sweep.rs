//! Figures of a sweep (`stinv sweep --figures`): a metric against one swept parameter (every
//! variant a dot, the worst per value joined by a line, on a logarithmic axis when every value
//! is positive), or the histogram of a metric over Monte Carlo variants. Written as PNG and SVG
//! like the tracking figures. Failed variants (NaN metrics) are left out and counted in the
//! subtitle.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use super::{
    write_pair, FigureError, AXIS_DESC_SIZE, BLUE_C, FAMILY, GRID_LIGHT, RED_C, TICK_SIZE,
    TITLE_SIZE,
};

/// Width and height of a sweep figure (px).
const SIZE: (u32, u32) = (1200, 800);

/// What a sweep figure shows.
#[derive(Debug, Clone, Copy)]
pub enum SweepPlot<'a> {
    /// `metric` against one parameter: `x[k]` the parameter of variant `k`, `y[k]` its
    /// metric (NaN for a failed variant), `diverged[k]` drawn as a red cross.
    Against {
        /// The parameter's name (the x axis).
        parameter: &'a str,
        /// Its value per variant.
        x: &'a [f64],
        /// The metric per variant.
        y: &'a [f64],
        /// Whether each variant diverged.
        diverged: &'a [bool],
    },
    /// The histogram of the metric over the variants (NaN for a failed one).
    Histogram {
        /// The metric per variant.
        values: &'a [f64],
    },
}

/// A sweep figure to draw.
#[derive(Debug, Clone, Copy)]
pub struct SweepFigure<'a> {
    /// The title.
    pub title: &'a str,
    /// The metric's name (the y axis, or the histogram's x axis).
    pub metric: &'a str,
    /// The data.
    pub plot: SweepPlot<'a>,
}

/// A checked figure: the finite points, the bins, the axis ranges.
struct Prepared {
    title: String,
    subtitle: String,
    x_desc: String,
    y_desc: String,
    x_range: (f64, f64),
    y_range: (f64, f64),
    /// The y values are log10 of the metric.
    log_y: bool,
    /// Dots (x, y, diverged).
    dots: Vec<(f64, f64, bool)>,
    /// The line through the worst value per x.
    line: Vec<(f64, f64)>,
    /// Histogram bars (lo, hi, count).
    bars: Vec<(f64, f64, f64)>,
}

/// A range that is never empty: a single value gets a margin of its own size (or 1).
fn padded(lo: f64, hi: f64, fraction: f64) -> (f64, f64) {
    let span = hi - lo;
    let pad = if span > 0.0 {
        span * fraction
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

fn bounds(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

impl Prepared {
    fn new(fig: &SweepFigure<'_>) -> Result<Self, FigureError> {
        let data = |m: String| FigureError::Data(m);
        match fig.plot {
            SweepPlot::Against {
                parameter,
                x,
                y,
                diverged,
            } => {
                if x.len() != y.len() || x.len() != diverged.len() {
                    return Err(data(format!(
                        "{} parameter values, {} metrics and {} divergence flags",
                        x.len(),
                        y.len(),
                        diverged.len()
                    )));
                }
                if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                    return Err(data(format!("{parameter}[{k}] = {} is not finite", x[k])));
                }
                let ran: Vec<usize> = (0..y.len()).filter(|&k| y[k].is_finite()).collect();
                if ran.is_empty() {
                    return Err(data(format!(
                        "no variant has a finite {} to draw",
                        fig.metric
                    )));
                }
                let log_y = ran.iter().all(|&k| y[k] > 0.0);
                let yv = |k: usize| if log_y { y[k].log10() } else { y[k] };
                let dots: Vec<(f64, f64, bool)> =
                    ran.iter().map(|&k| (x[k], yv(k), diverged[k])).collect();
                let mut line: Vec<(f64, f64)> = Vec::new();
                let mut sorted = dots.clone();
                sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
                for (px, py, _) in sorted {
                    match line.last_mut() {
                        Some(last) if last.0 == px => last.1 = last.1.max(py),
                        _ => line.push((px, py)),
                    }
                }
                let (x0, x1) = bounds(dots.iter().map(|d| d.0));
                let (y0, y1) = bounds(dots.iter().map(|d| d.1));
                let failed = y.len() - ran.len();
                Ok(Self {
                    title: fig.title.to_string(),
                    subtitle: subtitle(y.len(), failed),
                    x_desc: parameter.to_string(),
                    y_desc: if log_y {
                        format!("{} (log scale)", fig.metric)
                    } else {
                        fig.metric.to_string()
                    },
                    x_range: padded(x0, x1, 0.04),
                    y_range: padded(y0, y1, 0.06),
                    log_y,
                    dots,
                    line,
                    bars: Vec::new(),
                })
            }
            SweepPlot::Histogram { values } => {
                let ran: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
                if ran.is_empty() {
                    return Err(data(format!(
                        "no variant has a finite {} to draw",
                        fig.metric
                    )));
                }
                let (lo, hi) = bounds(ran.iter().copied());
                let n_bins = ((ran.len() as f64).sqrt() as usize).clamp(5, 50);
                let (lo, hi) = if hi > lo {
                    (lo, hi)
                } else {
                    padded(lo, hi, 0.0)
                };
                let width = (hi - lo) / n_bins as f64;
                let mut counts = vec![0usize; n_bins];
                for v in &ran {
                    let b = (((v - lo) / width) as usize).min(n_bins - 1);
                    counts[b] += 1;
                }
                let bars: Vec<(f64, f64, f64)> = counts
                    .iter()
                    .enumerate()
                    .map(|(i, &c)| (lo + width * i as f64, lo + width * (i + 1) as f64, c as f64))
                    .collect();
                let top = counts.iter().copied().max().unwrap_or(1) as f64;
                Ok(Self {
                    title: fig.title.to_string(),
                    subtitle: subtitle(values.len(), values.len() - ran.len()),
                    x_desc: fig.metric.to_string(),
                    y_desc: "count (variants)".into(),
                    x_range: padded(lo, hi, 0.02),
                    y_range: (0.0, top * 1.08),
                    log_y: false,
                    dots: Vec::new(),
                    line: Vec::new(),
                    bars,
                })
            }
        }
    }
}

fn subtitle(total: usize, failed: usize) -> String {
    if failed == 0 {
        format!("{total} variants")
    } else {
        format!("{total} variants, {failed} failed (not drawn)")
    }
}

fn text_style(size: u32, bold: bool) -> TextStyle<'static> {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    (FAMILY, size, style).into_font().color(&BLACK)
}

/// A tick label: short decimals, or scientific for tiny or huge values.
fn label(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn render<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: &Prepared) -> Result<(), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(de)?;
    let (width, _) = root.dim_in_pixel();
    let centre = Pos::new(HPos::Center, VPos::Top);
    root.draw_text(
        &p.title,
        &text_style(TITLE_SIZE, true).pos(centre),
        (width as i32 / 2, 14),
    )
    .map_err(de)?;
    root.draw_text(
        &p.subtitle,
        &text_style(AXIS_DESC_SIZE, false).pos(centre),
        (width as i32 / 2, 58),
    )
    .map_err(de)?;
    let body = root.margin(96, 20, 20, 30);
    let mut chart = ChartBuilder::on(&body)
        .x_label_area_size(70)
        .y_label_area_size(110)
        .build_cartesian_2d(p.x_range.0..p.x_range.1, p.y_range.0..p.y_range.1)
        .map_err(de)?;
    let log_y = p.log_y;
    let y_label = move |v: &f64| {
        if log_y {
            label(10f64.powf(*v))
        } else {
            label(*v)
        }
    };
    chart
        .configure_mesh()
        .light_line_style(GRID_LIGHT)
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .axis_desc_style(text_style(AXIS_DESC_SIZE, false))
        .label_style(text_style(TICK_SIZE, false))
        .x_label_formatter(&|v| label(*v))
        .y_label_formatter(&y_label)
        .x_labels(10)
        .y_labels(8)
        .draw()
        .map_err(de)?;
    if !p.bars.is_empty() {
        chart
            .draw_series(
                p.bars
                    .iter()
                    .map(|&(a, b, c)| Rectangle::new([(a, 0.0), (b, c)], BLUE_C.mix(0.8).filled())),
            )
            .map_err(de)?;
        chart
            .draw_series(
                p.bars
                    .iter()
                    .map(|&(a, b, c)| Rectangle::new([(a, 0.0), (b, c)], WHITE.stroke_width(1))),
            )
            .map_err(de)?;
    }
    if p.line.len() > 1 {
        chart
            .draw_series(LineSeries::new(
                p.line.iter().copied(),
                BLUE_C.stroke_width(2),
            ))
            .map_err(de)?;
    }
    chart
        .draw_series(
            p.dots
                .iter()
                .filter(|d| !d.2)
                .map(|&(x, y, _)| Circle::new((x, y), 5, BLUE_C.filled())),
        )
        .map_err(de)?;
    chart
        .draw_series(
            p.dots
                .iter()
                .filter(|d| d.2)
                .map(|&(x, y, _)| Cross::new((x, y), 7, RED_C.stroke_width(3))),
        )
        .map_err(de)?;
    Ok(())
}

/// Write `<dir>/<stem>.png` and `<dir>/<stem>.svg` of a sweep; returns the paths written.
///
/// # Errors
/// [`FigureError::Data`] for arrays of different lengths, a non-finite parameter value (named
/// with its index), no finite metric at all, or an invalid `stem` (as
/// [`write_tracking_figure`](super::write_tracking_figure)); [`FigureError::Draw`] (with the
/// path) when the directory cannot be created or a file cannot be written.
pub fn write_sweep_figure(
    dir: &Path,
    stem: &str,
    fig: &SweepFigure<'_>,
) -> Result<Vec<PathBuf>, FigureError> {
    let prepared = Prepared::new(fig)?;
    write_pair(
        dir,
        stem,
        SIZE,
        |root| render(root, &prepared),
        |root| render(root, &prepared),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_worst_value_per_parameter_value_is_joined_and_failed_rows_are_left_out() {
        let fig = SweepFigure {
            title: "t",
            metric: "max_abs_error",
            plot: SweepPlot::Against {
                parameter: "m_p",
                x: &[0.1, 0.1, 0.2, 0.3],
                y: &[1e-3, 1e-1, f64::NAN, 1e-2],
                diverged: &[false, false, false, true],
            },
        };
        let p = Prepared::new(&fig).unwrap();
        assert!(p.log_y);
        assert_eq!(p.line, [(0.1, -1.0), (0.3, -2.0)]);
        assert_eq!(p.dots.len(), 3);
        assert!(p.subtitle.contains("1 failed"));
    }

    #[test]
    fn histogram_counts_every_finite_value_once() {
        let values: Vec<f64> = (0..100).map(|i| f64::from(i) / 99.0).collect();
        let fig = SweepFigure {
            title: "t",
            metric: "max_abs_error",
            plot: SweepPlot::Histogram { values: &values },
        };
        let p = Prepared::new(&fig).unwrap();
        // sqrt(100) = 10 bins of 10 values each over [0, 1].
        assert_eq!(p.bars.len(), 10);
        assert!(p.bars.iter().all(|b| b.2 == 10.0), "{:?}", p.bars);
        assert_eq!(p.bars[0].0, 0.0);
        assert!((p.bars[9].1 - 1.0).abs() < 1e-12);
        let e = Prepared::new(&SweepFigure {
            title: "t",
            metric: "max_abs_error",
            plot: SweepPlot::Histogram {
                values: &[f64::NAN],
            },
        })
        .err()
        .unwrap();
        assert!(e.to_string().contains("no variant"), "{e}");
    }
}
