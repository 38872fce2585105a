//! Data preparation, independent of the backend: validation, ranges, clipping and decimation of
//! the series, and the panels' plan.

use plotters::style::RGBColor;

use super::{FigureError, TrackingFigure, Units, BLUE_C, MAX_BUCKETS, ORANGE_C, RED_C};

/// One polyline in data coordinates (possibly several pieces after clipping).
pub(crate) struct Series {
    pub(crate) label: String,
    pub(crate) pieces: Vec<Vec<(f64, f64)>>,
    pub(crate) color: RGBColor,
    pub(crate) dashed: bool,
}

/// One panel: its caption, axis description, value range and series.
pub(crate) struct Panel {
    pub(crate) caption: String,
    pub(crate) y_desc: String,
    pub(crate) y_range: (f64, f64),
    pub(crate) series: Vec<Series>,
    pub(crate) zero_line: bool,
}

/// Everything to draw, validated and prepared.
pub(crate) struct Plan {
    pub(crate) title: String,
    pub(crate) x_range: (f64, f64),
    pub(crate) panels: Vec<Panel>,
}

/// Check that every value of `v` is finite; the error names `name` and the index.
pub(crate) fn check_finite(name: &str, v: &[f64]) -> Result<(), FigureError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(FigureError::Data(format!(
            "{name}[{i}] = {} is not finite",
            v[i]
        ))),
        None => Ok(()),
    }
}

/// (min, max) of finite values; `None` if empty.
pub(crate) fn min_max(v: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    v.into_iter().fold(None, |acc, x| match acc {
        None => Some((x, x)),
        Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
    })
}

/// Pad a value range so that it is never degenerate and the data do not touch the frame.
pub(crate) fn padded_range(lo: f64, hi: f64, name: &str) -> Result<(f64, f64), FigureError> {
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
pub(crate) fn clip_polyline(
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
pub(crate) fn decimate(
    piece: Vec<(f64, f64)>,
    x_lo: f64,
    x_hi: f64,
    buckets: usize,
) -> Vec<(f64, f64)> {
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
pub(crate) fn make_series(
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
pub(crate) fn series_range<'s>(series: impl IntoIterator<Item = &'s Series>) -> Option<(f64, f64)> {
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
pub(crate) fn robust_range(series: &[Series]) -> Option<(f64, f64)> {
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
pub(crate) fn off_scale_note(s: &Series, range: (f64, f64), unit: &str) -> String {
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
pub(crate) fn fmt_sig(v: f64) -> String {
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
pub(crate) fn fmt_mag(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if (1e-2..1e4).contains(&v.abs()) {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
    }
}

impl Plan {
    pub(crate) fn new(fig: &TrackingFigure<'_>, units: &Units<'_>) -> Result<Self, FigureError> {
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
                "y \u{2212} y_d  (max |y \u{2212} y_d| = {}{})",
                fmt_mag(e_max),
                units.output_suffix()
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
            s.label.push_str(&off_scale_note(s, in_range, units.input));
        }

        Ok(Plan {
            title: fig.title.to_string(),
            x_range,
            panels: vec![
                Panel {
                    caption: "Output tracking".into(),
                    y_desc: units.output_desc(),
                    y_range: out_range,
                    series: vec![s_y, s_yd],
                    zero_line: false,
                },
                Panel {
                    caption: "Tracking error".into(),
                    y_desc: units.error_desc(),
                    y_range: err_range,
                    series: vec![s_e],
                    zero_line: true,
                },
                Panel {
                    caption: units.input_caption.to_string(),
                    y_desc: units.input_desc(),
                    y_range: in_range,
                    series: inputs,
                    zero_line: false,
                },
            ],
        })
    }
}
