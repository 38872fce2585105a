//! Rendering tests of `stinv_report::figures`: synthetic tracking data like the paper's
//! Figure 2 is drawn to PNG and SVG, and bad data is rejected.

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use stinv_report::figures::{write_tracking_figure, FigureError, TrackingFigure};

/// A fresh, unique temporary directory (not yet created: the writer must create it).
fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    std::env::temp_dir().join(format!(
        "stinv_figures_{tag}_{}_{nanos}_{n}",
        std::process::id()
    ))
}

/// The paper's desired output: 0 before t = 1, 2(t-1) - sin(2 pi (t-1))/pi on [1, 2], 2 after.
fn desired(t: f64) -> f64 {
    if t <= 1.0 {
        0.0
    } else if t >= 2.0 {
        2.0
    } else {
        2.0 * (t - 1.0) - (2.0 * PI * (t - 1.0)).sin() / PI
    }
}

struct Data {
    t: Vec<f64>,
    y: Vec<f64>,
    yd: Vec<f64>,
    u: Vec<f64>,
    td: Vec<f64>,
    ud: Vec<f64>,
}

fn synthetic() -> Data {
    let n = 2501;
    let t: Vec<f64> = (0..n)
        .map(|i| 0.5 + 2.5 * i as f64 / (n - 1) as f64)
        .collect();
    let yd: Vec<f64> = t.iter().map(|&t| desired(t)).collect();
    let y: Vec<f64> = t
        .iter()
        .zip(&yd)
        .map(|(&t, &yd)| yd + 1e-3 * (-3.0 * (t - 0.5)).exp() * (20.0 * t).sin())
        .collect();
    let u: Vec<f64> = t.iter().map(|&t| 7.0 * (2.0 * PI * t).sin()).collect();
    // Nominal input on its own, wider and coarser grid (clipped to the run by the writer).
    let td: Vec<f64> = (0..=800).map(|i| i as f64 * 4.0 / 800.0).collect();
    let ud: Vec<f64> = td
        .iter()
        .map(|&t| 6.8 * (2.0 * PI * t).sin() * (-0.2 * (t - 1.5) * (t - 1.5)).exp())
        .collect();
    Data {
        t,
        y,
        yd,
        u,
        td,
        ud,
    }
}

fn figure<'a>(d: &'a Data, title: &'a str) -> TrackingFigure<'a> {
    TrackingFigure {
        title,
        t: &d.t,
        y: &d.y,
        yd: &d.yd,
        u: &d.u,
        u_d: Some((&d.td, &d.ud)),
    }
}

/// The text nodes of an SVG written by plotters (`<text ...>content</text>`), unescaped.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("</text>")
        .filter_map(|chunk| {
            let start = chunk.rfind("<text")?;
            let open_end = chunk[start..].find('>')? + start + 1;
            Some(
                chunk[open_end..]
                    .trim()
                    .replace("&lt;", "<")
                    .replace("&gt;", ">")
                    .replace("&quot;", "\"")
                    .replace("&apos;", "'")
                    .replace("&amp;", "&"),
            )
        })
        .collect()
}

/// Width and height from the IHDR chunk of a PNG file.
fn png_dims(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 24, "PNG too short");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is IHDR");
    let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    (w, h)
}

#[test]
fn renders_png_and_svg() {
    let d = synthetic();
    let dir = temp_dir("render");
    let fig = figure(
        &d,
        "Figure 2: Simulation by stable inversion (synthetic data)",
    );
    let paths = write_tracking_figure(&dir, "fig2", &fig).unwrap();
    assert_eq!(paths, vec![dir.join("fig2.png"), dir.join("fig2.svg")]);

    let png = std::fs::read(&paths[0]).unwrap();
    assert_eq!(png_dims(&png), (1400, 1200));
    assert!(
        png.len() > 20_000,
        "PNG suspiciously small: {} bytes",
        png.len()
    );

    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(
        svg.starts_with("<svg"),
        "SVG header: {}",
        &svg[..svg.len().min(80)]
    );
    assert!(svg.contains("width=\"1400\"") && svg.contains("height=\"1200\""));
    let texts = svg_texts(&svg);
    for text in [
        "Figure 2: Simulation by stable inversion (synthetic data)",
        "time t (s)",
        "output y, y_d (rad)",
        "error y \u{2212} y_d (rad)",
        "input u (N m)",
        "output y",
        "desired y_d",
        "applied u",
        "nominal u_d (stable inverse)",
    ] {
        assert!(
            texts.iter().any(|t| t == text),
            "SVG lacks the text {text:?}: {texts:?}"
        );
    }
    assert!(texts
        .iter()
        .any(|t| t.starts_with("y \u{2212} y_d  (max |y \u{2212} y_d| = ")));
    assert!(svg.contains("font-family=\"sans-serif\""));
    // The error panel (errors ~1e-3 rad) uses scientific tick labels.
    assert!(
        texts
            .iter()
            .any(|t| t.ends_with("e-4") || t.ends_with("e-3")),
        "no scientific ticks in the SVG: {texts:?}"
    );

    // Keep a preview for people, when asked.
    if let Ok(p) = std::env::var("STINV_FIGURE_PREVIEW") {
        std::fs::copy(&paths[0], p).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn renders_without_nominal_input_and_with_exact_tracking() {
    let d = synthetic();
    let dir = temp_dir("exact");
    let fig = TrackingFigure {
        title: "",
        t: &d.t,
        y: &d.yd,
        yd: &d.yd,
        u: &d.u,
        u_d: None,
    };
    let paths = write_tracking_figure(&dir, "exact", &fig).unwrap();
    let png = std::fs::read(&paths[0]).unwrap();
    assert_eq!(png_dims(&png), (1400, 1200));
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(!svg.contains("nominal u_d"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_input_spike_is_clipped_and_noted() {
    let mut d = synthetic();
    // A PD law started from rest: a huge input for a few samples at the start.
    for (k, u) in d.u.iter_mut().take(5).enumerate() {
        *u = -200.0 + 10.0 * k as f64;
    }
    let dir = temp_dir("spike");
    let fig = TrackingFigure {
        u_d: None,
        ..figure(&d, "spike")
    };
    let paths = write_tracking_figure(&dir, "spike", &fig).unwrap();
    let texts = svg_texts(&std::fs::read_to_string(&paths[1]).unwrap());
    assert!(
        texts
            .iter()
            .any(|t| t == "applied u (off scale: min -200 N m at t = 0.5 s)"),
        "{texts:?}"
    );
    // The axis covers the bulk of the input (|u| <= 7), not the spike.
    assert!(
        !texts.iter().any(|t| t == "-200" || t == "-150"),
        "{texts:?}"
    );
    if let Ok(p) = std::env::var("STINV_FIGURE_SPIKE_PREVIEW") {
        std::fs::copy(&paths[0], p).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn extreme_but_finite_values_do_not_panic() {
    let t = [0.0, 1.0, 2.0];
    let dir = temp_dir("extreme");
    let cases: [[f64; 3]; 5] = [
        [1e-300, 2e-300, 1e-300],
        [1e200, -1e200, 3e200],
        [5.0, 5.0, 5.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0 + 1e-15, 1.0],
    ];
    for (k, v) in cases.iter().enumerate() {
        let fig = TrackingFigure {
            title: "extreme",
            t: &t,
            y: v,
            yd: &[0.0, 0.0, 0.0],
            u: v,
            u_d: Some((&t, v)),
        };
        let r = write_tracking_figure(&dir, &format!("case{k}"), &fig);
        assert!(r.is_ok(), "case {k}: {r:?}");
    }
    // Constant time: a degenerate time axis is widened, not an error.
    let fig = TrackingFigure {
        title: "constant t",
        t: &[1.0, 1.0],
        y: &[0.0, 1.0],
        yd: &[0.0, 1.0],
        u: &[0.0, 1.0],
        u_d: None,
    };
    write_tracking_figure(&dir, "constant_t", &fig).unwrap();
    // Values spanning more than f64 can represent are a data error, not a panic.
    let fig = TrackingFigure {
        title: "overflow",
        t: &t,
        y: &[-1e308, 1e308, 0.0],
        yd: &[0.0, 0.0, 0.0],
        u: &[0.0, 0.0, 0.0],
        u_d: None,
    };
    assert!(matches!(
        write_tracking_figure(&dir, "overflow", &fig),
        Err(FigureError::Data(_))
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn data_error(fig: &TrackingFigure<'_>) -> String {
    let dir = temp_dir("bad");
    match write_tracking_figure(&dir, "bad", fig) {
        Err(FigureError::Data(m)) => {
            assert!(!dir.join("bad.png").exists());
            let _ = std::fs::remove_dir_all(&dir);
            m
        }
        other => panic!("expected FigureError::Data, got {other:?}"),
    }
}

#[test]
fn bad_data_is_a_data_error() {
    let d = synthetic();
    let good = figure(&d, "bad");

    let short_y = &d.y[..d.y.len() - 1];
    let m = data_error(&TrackingFigure { y: short_y, ..good });
    assert!(m.contains("y has 2500 points") && m.contains("2501"), "{m}");

    let mut y = d.y.clone();
    y[17] = f64::NAN;
    let m = data_error(&TrackingFigure { y: &y, ..good });
    assert!(m.contains("y[17]"), "{m}");

    let mut u = d.u.clone();
    u[2500] = f64::INFINITY;
    let m = data_error(&TrackingFigure { u: &u, ..good });
    assert!(m.contains("u[2500]"), "{m}");

    let mut t = d.t.clone();
    t[3] = f64::NEG_INFINITY;
    let m = data_error(&TrackingFigure { t: &t, ..good });
    assert!(m.contains("t[3]"), "{m}");

    let mut ud = d.ud.clone();
    ud[5] = f64::NAN;
    let m = data_error(&TrackingFigure {
        u_d: Some((&d.td, &ud)),
        ..good
    });
    assert!(m.contains("u_d[5]"), "{m}");

    let m = data_error(&TrackingFigure {
        u_d: Some((&d.td, &d.ud[..10])),
        ..good
    });
    assert!(m.contains("u_d"), "{m}");

    let m = data_error(&TrackingFigure {
        t: &[0.0],
        y: &[0.0],
        yd: &[0.0],
        u: &[0.0],
        u_d: None,
        title: "one point",
    });
    assert!(m.contains("at least 2"), "{m}");

    let m = data_error(&TrackingFigure {
        t: &[],
        y: &[],
        yd: &[],
        u: &[],
        u_d: None,
        title: "empty",
    });
    assert!(m.contains("at least 2"), "{m}");

    // Differences that overflow are caught too.
    let m = data_error(&TrackingFigure {
        t: &[0.0, 1.0],
        y: &[f64::MAX, 0.0],
        yd: &[-f64::MAX, 0.0],
        u: &[0.0, 0.0],
        u_d: None,
        title: "overflow",
    });
    assert!(m.contains("y - yd"), "{m}");
}

#[test]
fn bad_stem_is_a_data_error() {
    let d = synthetic();
    let good = figure(&d, "stem");
    let dir = temp_dir("stem");
    for stem in ["", "a/b", "..", "a\\b"] {
        assert!(
            matches!(
                write_tracking_figure(&dir, stem, &good),
                Err(FigureError::Data(_))
            ),
            "stem {stem:?}"
        );
    }
    assert!(!dir.exists());
}
