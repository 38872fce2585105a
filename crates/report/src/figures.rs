//! Figures like the paper's Figures 2 and 3 ("Simulation by Stable Inversion" and
//! "Simulation by input/output linearization").
//!
//! [`write_tracking_figure`] draws one closed-loop tracking run as three stacked panels that
//! share the time axis:
//!
//! 1. the output `y` (solid blue) and the desired output `y_d` (dashed orange), in rad;
//! 2. the tracking error `y - y_d` (red) with a zero line, on an axis that adapts to tiny
//!    errors (scientific tick labels with one common exponent when the range is small);
//! 3. the applied input `u` (solid blue) and, if given, the nominal input `u_d` of the stable
//!    inverse (dashed orange), in N m.
//!
//! The same figure is written as PNG (rasterised with the embedded DejaVu Sans font, so no
//! system fonts are needed) and as SVG.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::{DashedPathElement, MultiLineText, PathElement};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle, RGBColor, ShapeStyle};

/// A tracking run to draw.
#[derive(Debug, Clone, Copy)]
pub struct TrackingFigure<'a> {
    /// Title over the figure (e.g. "Figure 2: stable inversion, law (25)").
    pub title: &'a str,
    /// Times of the closed-loop run (s).
    pub t: &'a [f64],
    /// Output y = theta_l - theta_p (rad).
    pub y: &'a [f64],
    /// Desired output y_d (rad).
    pub yd: &'a [f64],
    /// Applied input u (N m).
    pub u: &'a [f64],
    /// Nominal input u_d of the stable inverse on its own time grid, if any: (t, u_d).
    pub u_d: Option<(&'a [f64], &'a [f64])>,
}

/// Errors of figure writing.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// Drawing or encoding failed.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// Input arrays of different lengths or empty.
    #[error("figure data: {0}")]
    Data(String),
}

/// Width of the written figures (px; the SVG uses the same user units).
const WIDTH: u32 = 1400;
/// Height of the written figures (px).
const HEIGHT: u32 = 1200;
/// The font family registered with the embedded DejaVu Sans and used for every text.
const FAMILY: &str = "sans-serif";
/// At most this many points per drawn polyline; longer series are reduced per time bucket
/// (first, min, max, last), which keeps the drawn envelope exact at this resolution.
const MAX_BUCKETS: usize = 2400;

const BLUE_C: RGBColor = RGBColor(31, 119, 180);
const ORANGE_C: RGBColor = RGBColor(255, 127, 14);
const RED_C: RGBColor = RGBColor(200, 30, 40);
const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);
const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);

const TITLE_SIZE: u32 = 34;
const CAPTION_SIZE: u32 = 25;
const AXIS_DESC_SIZE: u32 = 24;
const TICK_SIZE: u32 = 21;
const LEGEND_SIZE: u32 = 22;

/// Register the embedded DejaVu Sans (regular and bold) under [`FAMILY`] once per process.
fn ensure_fonts() -> Result<(), String> {
    static FONTS: OnceLock<Result<(), String>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the embedded DejaVu Sans regular font is invalid".to_string())?;
            register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| "the embedded DejaVu Sans bold font is invalid".to_string())
        })
        .clone()
}

/// Write `<dir>/<stem>.png` and `<dir>/<stem>.svg`; returns the paths written.
///
/// The figure has a title and three stacked panels over the time span of `fig.t`: output and
/// desired output, tracking error `y - y_d`, and input `u` with the nominal input `u_d` when
/// given (clipped to the time span of the run). `dir` is created if missing. Both files show
/// the same content at 1400 x 1200 px.
///
/// # Errors
/// [`FigureError::Data`] if `t`, `y`, `yd` and `u` differ in length or have fewer than two
/// points, if the two arrays of `u_d` differ in length or have fewer than two points, if any
/// value is not finite (the message names the array and the index), or if `stem` is empty or
/// contains a path separator. [`FigureError::Draw`] (with the path) if the directory cannot be
/// created or drawing / encoding a file fails.
pub fn write_tracking_figure(
    dir: &Path,
    stem: &str,
    fig: &TrackingFigure<'_>,
) -> Result<Vec<PathBuf>, FigureError> {
    if stem.is_empty() || stem.contains(['/', '\\']) || stem == "." || stem == ".." {
        return Err(FigureError::Data(format!(
            "invalid file stem {stem:?} (must be a plain, non-empty file name)"
        )));
    }
    let plan = Plan::new(fig)?;
    std::fs::create_dir_all(dir).map_err(|e| FigureError::Draw {
        path: dir.display().to_string(),
        message: format!("cannot create directory: {e}"),
    })?;
    ensure_fonts().map_err(|message| FigureError::Draw {
        path: dir.display().to_string(),
        message,
    })?;

    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let draw_err = |path: &Path, message: String| FigureError::Draw {
        path: path.display().to_string(),
        message,
    };

    {
        let root = BitMapBackend::new(&png, (WIDTH, HEIGHT)).into_drawing_area();
        render(&root, &plan).map_err(|m| draw_err(&png, m))?;
        root.present().map_err(|e| draw_err(&png, e.to_string()))?;
    }
    {
        let root = SVGBackend::new(&svg, (WIDTH, HEIGHT)).into_drawing_area();
        render(&root, &plan).map_err(|m| draw_err(&svg, m))?;
        root.present().map_err(|e| draw_err(&svg, e.to_string()))?;
    }
    Ok(vec![png, svg])
}

// ---------------------------------------------------------------------------------------------
// Data preparation (independent of the backend).

/// One polyline in data coordinates (possibly several pieces after clipping).
struct Series {
    label: String,
    pieces: Vec<Vec<(f64, f64)>>,
    color: RGBColor,
    dashed: bool,
}

/// One panel: its caption, axis description, value range and series.
struct Panel {
    caption: &'static str,
    y_desc: &'static str,
    y_range: (f64, f64),
    series: Vec<Series>,
    zero_line: bool,
}

/// Everything to draw, validated and prepared.
struct Plan {
    title: String,
    x_range: (f64, f64),
    panels: Vec<Panel>,
}

/// Check that every value of `v` is finite; the error names `name` and the index.
fn check_finite(name: &str, v: &[f64]) -> Result<(), FigureError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(FigureError::Data(format!(
            "{name}[{i}] = {} is not finite",
            v[i]
        ))),
        None => Ok(()),
    }
}

/// (min, max) of finite values; `None` if empty.
fn min_max(v: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    v.into_iter().fold(None, |acc, x| match acc {
        None => Some((x, x)),
        Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
    })
}

/// Pad a value range so that it is never degenerate and the data do not touch the frame.
fn padded_range(lo: f64, hi: f64, name: &str) -> Result<(f64, f64), FigureError> {
    let span = hi - lo;
    if !span.is_finite() {
        return Err(FigureError::Data(format!(
            "the values of {name} span too large a range to draw ({lo:e} to {hi:e})"
        )));
    }
    let mag = lo.abs().max(hi.abs());
    // Smallest span drawn: keeps the tick computation well-conditioned.
    let min_span = (mag * 1e-9).max(1e-12);
    let (lo, hi) = if span < min_span {
        let c = 0.5 * (lo + hi);
        (c - 0.5 * min_span, c + 0.5 * min_span)
    } else {
        (lo, hi)
    };
    let span = hi - lo;
    let (lo, hi) = (lo - 0.06 * span, hi + 0.06 * span);
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(FigureError::Data(format!(
            "the values of {name} are too large to draw ({lo:e} to {hi:e})"
        )));
    }
    Ok((lo, hi))
}

/// Clip the polyline through `pts` to the box `x_lo <= x <= x_hi`, `y_lo <= y <= y_hi`
/// (bounds may be infinite), cutting segments at the box edges (Liang-Barsky); returns the
/// visible pieces.
fn clip_polyline(
    pts: &[(f64, f64)],
    (x_lo, x_hi): (f64, f64),
    (y_lo, y_hi): (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= x_lo && p.0 <= x_hi && p.1 >= y_lo && p.1 <= y_hi;
    let mut pieces = Vec::new();
    if pts.len() == 1 {
        if inside(pts[0]) {
            pieces.push(pts.to_vec());
        }
        return pieces;
    }
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, pieces: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() > 1 {
            pieces.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x_lo),
            (dx, x_hi - a.0),
            (-dy, a.1 - y_lo),
            (dy, y_hi - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            flush(&mut cur, &mut pieces);
            continue;
        }
        let start = if t0 > 0.0 {
            (a.0 + t0 * dx, a.1 + t0 * dy)
        } else {
            a
        };
        let end = if t1 < 1.0 {
            (a.0 + t1 * dx, a.1 + t1 * dy)
        } else {
            b
        };
        if cur.last() != Some(&start) {
            flush(&mut cur, &mut pieces);
            cur.push(start);
        }
        cur.push(end);
        if t1 < 1.0 {
            flush(&mut cur, &mut pieces);
        }
    }
    flush(&mut cur, &mut pieces);
    pieces
}

/// Reduce a long polyline to at most about `4 * buckets` points: per run of points in the same
/// time bucket keep the first, the minimum, the maximum and the last (in their original order).
fn decimate(piece: Vec<(f64, f64)>, x_lo: f64, x_hi: f64, buckets: usize) -> Vec<(f64, f64)> {
    if piece.len() <= 4 * buckets || x_hi <= x_lo {
        return piece;
    }
    let bucket_of = |x: f64| {
        let b = ((x - x_lo) / (x_hi - x_lo) * buckets as f64).floor();
        b.clamp(0.0, (buckets - 1) as f64) as usize
    };
    let mut out = Vec::with_capacity(4 * buckets + 4);
    let mut start = 0;
    while start < piece.len() {
        let b = bucket_of(piece[start].0);
        let mut end = start + 1;
        while end < piece.len() && bucket_of(piece[end].0) == b {
            end += 1;
        }
        let run = &piece[start..end];
        let (mut imin, mut imax) = (0, 0);
        for (i, p) in run.iter().enumerate() {
            if p.1 < run[imin].1 {
                imin = i;
            }
            if p.1 > run[imax].1 {
                imax = i;
            }
        }
        let mut keep = [0, imin, imax, run.len() - 1];
        keep.sort_unstable();
        let mut last = usize::MAX;
        for i in keep {
            if i != last {
                out.push(run[i]);
                last = i;
            }
        }
        start = end;
    }
    out
}

/// Build a series clipped to the time span and reduced for drawing.
fn make_series(
    label: impl Into<String>,
    xs: &[f64],
    ys: &[f64],
    x_range: (f64, f64),
    color: RGBColor,
    dashed: bool,
) -> Series {
    let pts: Vec<(f64, f64)> = xs.iter().copied().zip(ys.iter().copied()).collect();
    let all = (f64::NEG_INFINITY, f64::INFINITY);
    let pieces = clip_polyline(&pts, x_range, all)
        .into_iter()
        .map(|p| decimate(p, x_range.0, x_range.1, MAX_BUCKETS))
        .collect();
    Series {
        label: label.into(),
        pieces,
        color,
        dashed,
    }
}

/// The (min, max) of the drawn values of some series.
fn series_range<'s>(series: impl IntoIterator<Item = &'s Series>) -> Option<(f64, f64)> {
    min_max(
        series
            .into_iter()
            .flat_map(|s| s.pieces.iter().flatten().map(|p| p.1)),
    )
}

/// Values of the input panel whose full range exceeds this multiple of the range of their
/// central 98 % are drawn on the central range (plus half of it on either side), the spikes
/// clipped at the frame and noted in the legend: otherwise an initial transient of a few
/// samples (e.g. a PD law started from rest) flattens the rest of the input to a line.
const OFF_SCALE_RATIO: f64 = 10.0;

/// The value range of `series`, or the central range described at [`OFF_SCALE_RATIO`] when a
/// few outlying samples dominate.
fn robust_range(series: &[Series]) -> Option<(f64, f64)> {
    let (lo, hi) = series_range(series)?;
    let mut v: Vec<f64> = series
        .iter()
        .flat_map(|s| s.pieces.iter().flatten().map(|p| p.1))
        .collect();
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let (qlo, qhi) = (q(0.01), q(0.99));
    let rs = qhi - qlo;
    if rs > 0.0 && (hi - lo) > OFF_SCALE_RATIO * rs {
        Some((lo.max(qlo - 0.5 * rs), hi.min(qhi + 0.5 * rs)))
    } else {
        Some((lo, hi))
    }
}

/// Legend note for a series drawn partly off scale, e.g.
/// ` (off scale: min -201.3 N m at t = 0.5 s)`; empty if it fits in `range`.
fn off_scale_note(s: &Series, range: (f64, f64), unit: &str) -> String {
    let pts = || s.pieces.iter().flatten();
    let min = pts().min_by(|a, b| a.1.total_cmp(&b.1));
    let max = pts().max_by(|a, b| a.1.total_cmp(&b.1));
    let mut notes = Vec::new();
    if let Some(p) = min.filter(|p| p.1 < range.0) {
        notes.push(format!(
            "min {} {unit} at t = {} s",
            fmt_sig(p.1),
            fmt_sig(p.0)
        ));
    }
    if let Some(p) = max.filter(|p| p.1 > range.1) {
        notes.push(format!(
            "max {} {unit} at t = {} s",
            fmt_sig(p.1),
            fmt_sig(p.0)
        ));
    }
    if notes.is_empty() {
        String::new()
    } else {
        format!(" (off scale: {})", notes.join(", "))
    }
}

/// About four significant digits, plainly for ordinary magnitudes.
fn fmt_sig(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&a) {
        let d = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

/// Short engineering representation of a magnitude, e.g. `1.23e-4`.
fn fmt_mag(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&v.abs()) {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

impl Plan {
    fn new(fig: &TrackingFigure<'_>) -> Result<Self, FigureError> {
        let n = fig.t.len();
        if n < 2 {
            return Err(FigureError::Data(format!(
                "t has {n} point(s); at least 2 are needed"
            )));
        }
        for (name, v) in [("y", fig.y), ("yd", fig.yd), ("u", fig.u)] {
            if v.len() != n {
                return Err(FigureError::Data(format!(
                    "{name} has {} points but t has {n}",
                    v.len()
                )));
            }
        }
        for (name, v) in [("t", fig.t), ("y", fig.y), ("yd", fig.yd), ("u", fig.u)] {
            check_finite(name, v)?;
        }
        if let Some((td, ud)) = fig.u_d {
            if td.len() != ud.len() {
                return Err(FigureError::Data(format!(
                    "u_d has {} points but its time grid has {}",
                    ud.len(),
                    td.len()
                )));
            }
            if td.len() < 2 {
                return Err(FigureError::Data(format!(
                    "u_d has {} point(s); at least 2 are needed",
                    td.len()
                )));
            }
            check_finite("u_d time grid", td)?;
            check_finite("u_d", ud)?;
        }

        let (t_lo, t_hi) = min_max(fig.t.iter().copied()).unwrap_or((0.0, 1.0));
        let x_range = if t_hi > t_lo {
            if !(t_hi - t_lo).is_finite() {
                return Err(FigureError::Data(
                    "the times t span too large a range to draw".into(),
                ));
            }
            (t_lo, t_hi)
        } else {
            let half = (t_lo.abs() * 1e-6).max(0.5);
            (t_lo - half, t_lo + half)
        };

        let e: Vec<f64> = fig.y.iter().zip(fig.yd).map(|(a, b)| a - b).collect();
        check_finite("y - yd", &e)?;

        // Panel 1: output tracking.
        let s_y = make_series("output y", fig.t, fig.y, x_range, BLUE_C, false);
        let s_yd = make_series("desired y_d", fig.t, fig.yd, x_range, ORANGE_C, true);
        let (lo, hi) = series_range([&s_y, &s_yd]).unwrap_or((-1.0, 1.0));
        let out_range = padded_range(lo, hi, "y and y_d")?;

        // Panel 2: tracking error.
        let e_max = e.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let s_e = make_series(
            format!(
                "y \u{2212} y_d  (max |y \u{2212} y_d| = {} rad)",
                fmt_mag(e_max)
            ),
            fig.t,
            &e,
            x_range,
            RED_C,
            false,
        );
        let (lo, hi) = series_range([&s_e]).unwrap_or((0.0, 0.0));
        let (lo, hi) = if lo == 0.0 && hi == 0.0 {
            (-1e-3, 1e-3)
        } else {
            (lo.min(0.0), hi.max(0.0))
        };
        let err_range = padded_range(lo, hi, "y - yd")?;

        // Panel 3: input.
        let mut inputs = vec![make_series(
            "applied u",
            fig.t,
            fig.u,
            x_range,
            BLUE_C,
            false,
        )];
        if let Some((td, ud)) = fig.u_d {
            inputs.push(make_series(
                "nominal u_d (stable inverse)",
                td,
                ud,
                x_range,
                ORANGE_C,
                true,
            ));
        }
        let (lo, hi) = robust_range(&inputs).unwrap_or((-1.0, 1.0));
        let in_range = padded_range(lo, hi, "u and u_d")?;
        for s in &mut inputs {
            s.label.push_str(&off_scale_note(s, in_range, "N m"));
        }

        Ok(Plan {
            title: fig.title.to_string(),
            x_range,
            panels: vec![
                Panel {
                    caption: "Output tracking",
                    y_desc: "output y, y_d (rad)",
                    y_range: out_range,
                    series: vec![s_y, s_yd],
                    zero_line: false,
                },
                Panel {
                    caption: "Tracking error",
                    y_desc: "error y \u{2212} y_d (rad)",
                    y_range: err_range,
                    series: vec![s_e],
                    zero_line: true,
                },
                Panel {
                    caption: "Input torque",
                    y_desc: "input u (N m)",
                    y_range: in_range,
                    series: inputs,
                    zero_line: false,
                },
            ],
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Tick labels.

/// How the tick labels of one axis are written: plain decimals, or a mantissa with one common
/// exponent (e.g. `-1.5e-3`, `0`, `1.5e-3`) when the values are tiny or huge.
#[derive(Debug, Clone, Copy)]
struct TickFormat {
    exponent: Option<i32>,
    decimals: usize,
    /// Tick spacing; values below a millionth of it are written as `0`.
    step: f64,
}

impl TickFormat {
    /// Format for the ticks plotters places on `range` with at most `max_ticks` labels.
    fn new(range: (f64, f64), max_ticks: usize) -> Self {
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

    fn format(&self, v: f64) -> String {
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

// ---------------------------------------------------------------------------------------------
// Drawing (generic over the backend).

/// Candidate legend positions, in order of preference.
const LEGEND_POSITIONS: [SeriesLabelPosition; 6] = [
    SeriesLabelPosition::UpperLeft,
    SeriesLabelPosition::UpperRight,
    SeriesLabelPosition::LowerRight,
    SeriesLabelPosition::LowerLeft,
    SeriesLabelPosition::UpperMiddle,
    SeriesLabelPosition::LowerMiddle,
];

/// Legend geometry, mirroring plotters' own layout (see `SeriesLabelStyle::draw`).
const LEGEND_MARGIN: i32 = 10;
const LEGEND_SWATCH: i32 = 48;
/// Gap kept between the legend box and the data (px).
const LEGEND_CLEARANCE: i32 = 10;

/// Margins around each panel's plotting area (px).
const PANEL_MARGIN_RIGHT: u32 = 36;
const PANEL_MARGIN_TOP: u32 = 4;
const PANEL_MARGIN_BOTTOM: u32 = 6;
/// Height of the x tick-label area, and of the bottom one which also holds the time label.
const X_AREA: u32 = 36;
const X_AREA_BOTTOM: u32 = 76;
/// Maximum number of tick labels on the axes.
const X_TICKS: usize = 14;
const Y_TICKS: usize = 8;

/// A panel's final layout: where the caption and the chart go, the value range (with any
/// headroom made for the legend) and the legend position.
struct PanelLayout<DB: DrawingBackend> {
    caption_area: DrawingArea<DB, Shift>,
    chart_area: DrawingArea<DB, Shift>,
    y_range: (f64, f64),
    legend: SeriesLabelPosition,
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn text_style(size: u32, bold: bool) -> TextStyle<'static> {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    (FAMILY, size, style).into_font().color(&BLACK)
}

fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    bottom: bool,
    y_area: u32,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(area)
        .margin_top(PANEL_MARGIN_TOP)
        .margin_bottom(PANEL_MARGIN_BOTTOM)
        .margin_right(PANEL_MARGIN_RIGHT)
        .x_label_area_size(if bottom { X_AREA_BOTTOM } else { X_AREA })
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
}

fn render<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plan: &Plan) -> Result<(), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(de)?;
    let (width, _) = root.dim_in_pixel();

    // Title.
    let body = if plan.title.is_empty() {
        root.margin(12, 0, 0, 0)
    } else {
        let style = text_style(TITLE_SIZE, true);
        let (_, th) = root.estimate_text_size(&plan.title, &style).map_err(de)?;
        let (title_area, body) = root.split_vertically(th as i32 + 30);
        title_area
            .draw_text(
                &plan.title,
                &style.pos(Pos::new(HPos::Center, VPos::Top)),
                (width as i32 / 2, 14),
            )
            .map_err(de)?;
        body
    };
    let body = body.margin(0, 8, 10, 0);

    // Three panels; the bottom one also holds the time-axis description.
    let (_, body_h) = body.dim_in_pixel();
    let extra_bottom = (X_AREA_BOTTOM - X_AREA) as i32;
    let panel_h = (body_h as i32 - extra_bottom) / 3;
    let areas = body.split_by_breakpoints([] as [i32; 0], [panel_h, 2 * panel_h]);
    let cap_style = text_style(CAPTION_SIZE, true);
    let tick_style = text_style(TICK_SIZE, false);
    let n_panels = plan.panels.len();

    // Pass 1: value ranges with room for the legends.
    let mut layouts = Vec::with_capacity(n_panels);
    for (i, (panel, area)) in plan.panels.iter().zip(areas.iter()).enumerate() {
        let bottom = i + 1 == n_panels;
        let (_, ch) = area
            .estimate_text_size(panel.caption, &cap_style)
            .map_err(de)?;
        let (caption_area, chart_area) = area.split_vertically(ch as i32 + 10);
        let (y_range, legend) = fit_legend(&chart_area, plan.x_range, panel, bottom)?;
        layouts.push(PanelLayout {
            caption_area,
            chart_area,
            y_range,
            legend,
        });
    }

    // One label-area width for all panels, so that the plots line up.
    let mut max_label_w = 0;
    for l in &layouts {
        let fmt = TickFormat::new(l.y_range, Y_TICKS);
        let coord: RangedCoordf64 = (l.y_range.0..l.y_range.1).into();
        for v in coord.key_points(Y_TICKS) {
            let (w, _) = root
                .estimate_text_size(&fmt.format(v), &tick_style)
                .map_err(de)?;
            max_label_w = max_label_w.max(w);
        }
    }
    let y_area = 10 + AXIS_DESC_SIZE + 22 + max_label_w + 14;

    // Pass 2: draw.
    let x_fmt = TickFormat::new(plan.x_range, X_TICKS);
    for (i, (panel, layout)) in plan.panels.iter().zip(&layouts).enumerate() {
        let bottom = i + 1 == n_panels;
        // Caption centred over the plotting area.
        let (cw, _) = layout.caption_area.dim_in_pixel();
        let cx = (y_area as i32 + cw as i32 - PANEL_MARGIN_RIGHT as i32) / 2;
        layout
            .caption_area
            .draw_text(
                panel.caption,
                &cap_style.pos(Pos::new(HPos::Center, VPos::Top)),
                (cx, 6),
            )
            .map_err(de)?;
        draw_panel(
            &layout.chart_area,
            plan.x_range,
            &x_fmt,
            panel,
            layout,
            bottom,
            y_area,
        )?;
    }
    Ok(())
}

/// The value range of `panel`, widened if needed so that the legend does not cover the data,
/// and the legend position that needs the least widening (the first in order of preference
/// among those that need none). Uses a provisional label-area width; the final one differs by
/// a few pixels at most, which the legend clearance absorbs.
fn fit_legend<DB: DrawingBackend>(
    chart_area: &DrawingArea<DB, Shift>,
    x_range: (f64, f64),
    panel: &Panel,
    bottom: bool,
) -> Result<((f64, f64), SeriesLabelPosition), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let provisional_y_area = 130;
    let (w, h) = legend_geometry(panel)?;
    let chart = build_chart(
        chart_area,
        x_range,
        panel.y_range,
        bottom,
        provisional_y_area,
    )
    .map_err(de)?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
    let (lo, hi) = panel.y_range;
    let c = f64::from(LEGEND_CLEARANCE);
    // Fraction of the plot height taken by the legend box, its offset and clearance.
    let a = ((5.0 + f64::from(h) + c) / ph).min(0.6);
    let (w, x_span) = (f64::from(w), x_range.1 - x_range.0);
    let to_t = |px: f64| x_range.0 + px.clamp(0.0, pw) / pw * x_span;

    let mut best: Option<(f64, (f64, f64), SeriesLabelPosition)> = None;
    for pos in LEGEND_POSITIONS {
        let x0 = match pos {
            SeriesLabelPosition::UpperLeft | SeriesLabelPosition::LowerLeft => 5.0,
            SeriesLabelPosition::UpperRight | SeriesLabelPosition::LowerRight => pw - w - 5.0,
            _ => (pw - w) / 2.0,
        };
        let (t0, t1) = (to_t(x0 - c), to_t(x0 + w + c));
        // Extreme values of the data under the box's time span.
        let mut under: Option<(f64, f64)> = None;
        for s in &panel.series {
            for piece in &s.pieces {
                for p in clip_polyline(piece, (t0, t1), (f64::NEG_INFINITY, f64::INFINITY)) {
                    under = match (under, min_max(p.iter().map(|q| q.1))) {
                        (Some((l, h)), Some((pl, ph))) => Some((l.min(pl), h.max(ph))),
                        (u, None) => u,
                        (None, m) => m,
                    };
                }
            }
        }
        let upper = matches!(
            pos,
            SeriesLabelPosition::UpperLeft
                | SeriesLabelPosition::UpperRight
                | SeriesLabelPosition::UpperMiddle
        );
        // The smallest range keeping the data under the box outside the box's band:
        // (hi' - vmax) / (hi' - lo) >= a, resp. (vmin - lo') / (hi - lo') >= a.
        // Data off scale (clipped at the frame) under the box rule the position out: the
        // clipped line runs to the frame edge there.
        let range = match under {
            None => (lo, hi),
            Some((_, vmax)) if upper && vmax > hi => continue,
            Some((vmin, _)) if !upper && vmin < lo => continue,
            Some((_, vmax)) if upper => (lo, hi.max((vmax - a * lo) / (1.0 - a))),
            Some((vmin, _)) => (lo.min((vmin - a * hi) / (1.0 - a)), hi),
        };
        let growth = (range.1 - range.0) - (hi - lo);
        if !growth.is_finite() {
            continue;
        }
        if best.as_ref().is_none_or(|b| growth < b.0) {
            best = Some((growth, range, pos));
        }
    }
    Ok(match best {
        Some((_, range, pos)) => (range, pos),
        None => (panel.y_range, SeriesLabelPosition::UpperRight),
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x_range: (f64, f64),
    x_fmt: &TickFormat,
    panel: &Panel,
    layout: &PanelLayout<DB>,
    bottom: bool,
    y_area: u32,
) -> Result<(), String> {
    let de = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let y_fmt = TickFormat::new(layout.y_range, Y_TICKS);
    let mut chart = build_chart(area, x_range, layout.y_range, bottom, y_area).map_err(de)?;

    let x_label = |v: &f64| x_fmt.format(*v);
    let y_label = |v: &f64| y_fmt.format(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .max_light_lines(4)
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .label_style(text_style(TICK_SIZE, false))
        .axis_desc_style(text_style(AXIS_DESC_SIZE, false))
        .y_desc(panel.y_desc)
        .bold_line_style(GRID_BOLD.stroke_width(1))
        .light_line_style(GRID_LIGHT.stroke_width(1))
        .axis_style(BLACK.stroke_width(1));
    if bottom {
        mesh.x_desc("time t (s)");
    }
    mesh.draw().map_err(de)?;

    if panel.zero_line {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x_range.0, 0.0), (x_range.1, 0.0)],
                BLACK.mix(0.55).stroke_width(1),
            )))
            .map_err(de)?;
    }

    for s in &panel.series {
        let style: ShapeStyle = s.color.stroke_width(if s.dashed { 3 } else { 2 });
        // Clip to the frame: plotters itself does not clip paths to the plotting area.
        let mut visible: Vec<Vec<(f64, f64)>> = s
            .pieces
            .iter()
            .flat_map(|p| clip_polyline(p, x_range, layout.y_range))
            .collect();
        if visible.is_empty() {
            // Nothing in view: still list the series in the legend.
            visible.push(Vec::new());
        }
        let mut first = true;
        for piece in &visible {
            let anno = if s.dashed {
                chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        piece.iter().copied(),
                        14,
                        9,
                        style,
                    )))
                    .map_err(de)?
            } else {
                chart
                    .draw_series(std::iter::once(PathElement::new(piece.clone(), style)))
                    .map_err(de)?
            };
            if first {
                first = false;
                let dashed = s.dashed;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let pts = vec![(x, y), (x + LEGEND_SWATCH - 8, y)];
                    if dashed {
                        DashedPathElement::new(pts, 14, 9, style).into_dyn()
                    } else {
                        PathElement::new(pts, style).into_dyn()
                    }
                });
            }
        }
    }

    chart
        .configure_series_labels()
        .position(layout.legend.clone())
        .margin(LEGEND_MARGIN as u32)
        .legend_area_size(LEGEND_SWATCH as u32)
        .label_font(text_style(LEGEND_SIZE, false))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.35))
        .draw()
        .map_err(de)?;
    Ok(())
}

/// Size (px) of the legend box plotters will draw for `panel`.
fn legend_geometry(panel: &Panel) -> Result<(i32, i32), String> {
    let font = text_style(LEGEND_SIZE, false);
    let mut text = MultiLineText::<_, &str>::new((0, 0), &font);
    for s in &panel.series {
        text.push_line(s.label.as_str());
    }
    let (w, h) = text
        .estimate_dimension()
        .map_err(|e| format!("cannot lay out the legend: {e:?}"))?;
    Ok((w + LEGEND_SWATCH + 2 * LEGEND_MARGIN, h + 2 * LEGEND_MARGIN))
}
