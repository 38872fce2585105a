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

mod draw;
mod plan;
mod sweep;
mod ticks;

pub use sweep::{write_sweep_figure, SweepFigure, SweepPlot};

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle, RGBColor};

use draw::render;
use plan::Plan;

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

/// The units on a figure's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Units<'a> {
    /// The output's unit (`rad` for the robot; empty for none).
    pub output: &'a str,
    /// The input's unit (`N m` for the robot; empty for none).
    pub input: &'a str,
    /// The input panel's caption (`Input torque` for the robot).
    pub input_caption: &'a str,
}

impl Units<'_> {
    /// The robot's: rad and N m.
    pub const ROBOT: Units<'static> = Units {
        output: "rad",
        input: "N m",
        input_caption: "Input torque",
    };

    /// No units (a plant given as numbers).
    pub const NONE: Units<'static> = Units {
        output: "",
        input: "",
        input_caption: "Input",
    };

    fn paren(unit: &str) -> String {
        if unit.is_empty() {
            String::new()
        } else {
            format!(" ({unit})")
        }
    }

    pub(crate) fn output_suffix(&self) -> String {
        if self.output.is_empty() {
            String::new()
        } else {
            format!(" {}", self.output)
        }
    }

    pub(crate) fn output_desc(&self) -> String {
        format!("output y, y_d{}", Self::paren(self.output))
    }

    pub(crate) fn error_desc(&self) -> String {
        format!("error y \u{2212} y_d{}", Self::paren(self.output))
    }

    pub(crate) fn input_desc(&self) -> String {
        format!("input u{}", Self::paren(self.input))
    }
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
pub(crate) const WIDTH: u32 = 1400;
/// Height of the written figures (px).
pub(crate) const HEIGHT: u32 = 1200;
/// The font family registered with the embedded DejaVu Sans and used for every text.
pub(crate) const FAMILY: &str = "sans-serif";
/// At most this many points per drawn polyline; longer series are reduced per time bucket
/// (first, min, max, last), which keeps the drawn envelope exact at this resolution.
pub(crate) const MAX_BUCKETS: usize = 2400;

pub(crate) const BLUE_C: RGBColor = RGBColor(31, 119, 180);
pub(crate) const ORANGE_C: RGBColor = RGBColor(255, 127, 14);
pub(crate) const RED_C: RGBColor = RGBColor(200, 30, 40);
pub(crate) const GRID_BOLD: RGBColor = RGBColor(205, 205, 205);
pub(crate) const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);

pub(crate) const TITLE_SIZE: u32 = 34;
pub(crate) const CAPTION_SIZE: u32 = 25;
pub(crate) const AXIS_DESC_SIZE: u32 = 24;
pub(crate) const TICK_SIZE: u32 = 21;
pub(crate) const LEGEND_SIZE: u32 = 22;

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
    write_figure_with_units(dir, stem, fig, &Units::ROBOT)
}

/// [`write_tracking_figure`] with the axes in the given units (any plant).
///
/// # Errors
/// As [`write_tracking_figure`].
pub fn write_figure_with_units(
    dir: &Path,
    stem: &str,
    fig: &TrackingFigure<'_>,
    units: &Units<'_>,
) -> Result<Vec<PathBuf>, FigureError> {
    if stem.is_empty() || stem.contains(['/', '\\']) || stem == "." || stem == ".." {
        return Err(FigureError::Data(format!(
            "invalid file stem {stem:?} (must be a plain, non-empty file name)"
        )));
    }
    let plan = Plan::new(fig, units)?;
    write_pair(
        dir,
        stem,
        (WIDTH, HEIGHT),
        |root| render(root, &plan),
        |root| render(root, &plan),
    )
}

/// Write `<dir>/<stem>.png` (drawn by `png`) and `<dir>/<stem>.svg` (drawn by `svg`), each
/// through a temporary file renamed once complete; `dir` is created if missing.
pub(crate) fn write_pair(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    png_draw: impl Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
    svg_draw: impl Fn(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<Vec<PathBuf>, FigureError> {
    if stem.is_empty() || stem.contains(['/', '\\']) || stem == "." || stem == ".." {
        return Err(FigureError::Data(format!(
            "invalid file stem {stem:?} (must be a plain, non-empty file name)"
        )));
    }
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
    // Each file is drawn to a temporary file beside it and renamed once complete, so that a
    // failure (a full disk) never leaves a truncated figure.
    // (The image encoder picks the format from the extension, so the temporary name keeps it.)
    let tmp = |path: &Path| {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("tmp");
        path.with_file_name(format!(".{stem}.tmp-{}.{ext}", std::process::id()))
    };
    let finish = |tmp_path: &Path, path: &Path, drawn: Result<(), String>| {
        let done = drawn.and_then(|()| std::fs::rename(tmp_path, path).map_err(|e| e.to_string()));
        if let Err(message) = done {
            let _ = std::fs::remove_file(tmp_path);
            return Err(draw_err(path, message));
        }
        Ok(())
    };
    let png_tmp = tmp(&png);
    let drawn = (|| {
        let root = BitMapBackend::new(&png_tmp, size).into_drawing_area();
        png_draw(&root)?;
        root.present().map_err(|e| e.to_string())
    })();
    finish(&png_tmp, &png, drawn)?;
    let svg_tmp = tmp(&svg);
    let drawn = (|| {
        let root = SVGBackend::new(&svg_tmp, size).into_drawing_area();
        svg_draw(&root)?;
        root.present().map_err(|e| e.to_string())
    })();
    finish(&svg_tmp, &svg, drawn)?;
    Ok(vec![png, svg])
}
