//! End-to-end tests of `stinv sweep`: a grid row is `stinv simulate` of the same mismatch, the
//! rows do not depend on the thread count, a seeded Monte Carlo run is reproducible, and a bad
//! `--param` is named.

use std::path::Path;

mod common;
use common::{file, scratch, stinv};

const CART_POLE: &str = r#"
[system]
kind = "cart-pole"
parameters = { m_c = 1.0, m_p = 0.1, l = 0.5 }
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.5
height = 0.5
"#;

/// The fields of one CSV line (RFC 4180 quotes: `"a, ""b"""` is `a, "b"`).
fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// The CSV's header and rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("the CSV");
    let mut lines = text.lines();
    let header = fields(lines.next().expect("a header"));
    let rows = lines.map(fields).collect();
    (header, rows)
}

#[test]
fn a_grid_row_is_simulate_of_the_same_mismatch() {
    let dir = scratch("sweep", "grid");
    let cfg = file(&dir, "c.toml", CART_POLE);
    let csv = dir.join("sweep.csv");
    let out = stinv(&[
        "sweep",
        "--config",
        &cfg,
        "--param",
        "m_p=0.08:0.12:3",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Not a terminal: no progress line.
    assert!(!String::from_utf8_lossy(&out.stderr).contains("variants"));
    let (header, rows) = read_csv(&csv);
    assert_eq!(
        header,
        [
            "index",
            "m_p",
            "max_abs_error",
            "rms_error",
            "final_abs_error",
            "u_max",
            "max_internal",
            "diverged",
            "status",
            "message"
        ]
    );
    assert_eq!(rows.len(), 3);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k.to_string());
        let m_p: f64 = row[1].parse().unwrap();
        let mismatched = file(
            &dir,
            "m.toml",
            &format!("{CART_POLE}[plant]\nparameters = {{ m_p = {m_p:?} }}\n"),
        );
        let sim = stinv(&["simulate", "--config", &mismatched, "--json"]);
        assert!(sim.status.success());
        let json: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
        for (col, key) in [
            (2, "max_abs_error"),
            (3, "rms_error"),
            (4, "final_abs_error"),
            (5, "u_max"),
        ] {
            let got: f64 = row[col].parse().unwrap();
            let want = json[key].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want.abs(),
                "{key}: {got} vs {want}"
            );
        }
        assert_eq!(row[7], json["diverged"].to_string());
        assert_eq!((row[8].as_str(), row[9].as_str()), ("ok", ""));
    }
}

#[test]
fn a_failed_variant_is_a_row_and_the_others_are_untouched() {
    let dir = scratch("sweep", "failed");
    let cfg = file(&dir, "c.toml", CART_POLE);
    let run = |param: &str, name: &str| {
        let csv = dir.join(name);
        let out = stinv(&[
            "sweep",
            "--config",
            &cfg,
            "--param",
            param,
            "--out",
            csv.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (
            read_csv(&csv).1,
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    // A negative pole mass, which the cart-pole refuses by name.
    let (rows, summary) = run("m_p=0.09,-0.05,0.11", "bad.csv");
    let (clean, _) = run("m_p=0.09,0.11", "clean.csv");
    assert_eq!(rows.len(), 3);
    let bad = &rows[1];
    assert_eq!(&bad[..2], ["1", "-0.05"]);
    assert!(bad[2..7].iter().all(|v| v == "NaN"), "{bad:?}");
    assert_eq!((bad[7].as_str(), bad[8].as_str()), ("false", "failed"));
    for needle in ["variant 1", "m_p = -0.05", "m_p"] {
        assert!(bad[9].contains(needle), "{needle}: {}", bad[9]);
    }
    // The other rows are the sweep without the bad value, to the last digit, but for the
    // index (their position in the sweep).
    for (row, want) in [&rows[0], &rows[2]].into_iter().zip(&clean) {
        assert_eq!(row[1..], want[1..]);
        assert_eq!(row[8], "ok");
    }
    assert_eq!(rows[2][0], "2");
    assert!(
        summary.contains("failed            1 (first: variant 1"),
        "{summary}"
    );
}

#[test]
fn monte_carlo_is_reproducible_and_thread_independent() {
    let dir = scratch("sweep", "mc");
    let cfg = file(&dir, "c.toml", CART_POLE);
    let run = |threads: &str, name: &str| {
        let csv = dir.join(name);
        let out = stinv(&[
            "sweep",
            "--config",
            &cfg,
            "--param",
            "m_p=normal(0.1,0.005)",
            "--param",
            "l=uniform(0.48,0.52)",
            "--samples",
            "6",
            "--seed",
            "3",
            "--threads",
            threads,
            "--out",
            csv.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read_to_string(csv).unwrap()
    };
    let one = run("1", "one.csv");
    assert_eq!(one, run("2", "two.csv"));
    assert_eq!(one.lines().count(), 7);
    let values: Vec<f64> = one
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(
        values.windows(2).all(|w| w[0] != w[1]) && values.iter().all(|v| (v - 0.1).abs() < 0.03)
    );
}

#[test]
fn a_bad_param_is_named() {
    let dir = scratch("sweep", "bad");
    let cfg = file(&dir, "c.toml", CART_POLE);
    let csv = dir.join("never.csv");
    for (param, needle) in [
        ("m_p=0.1:0.2", "m_p=0.1:0.2"),
        ("l=normal(0.5,-1)", "sd must be >= 0"),
        ("k9=1", "'k9' is not a parameter of the cart-pole plant"),
    ] {
        let out = stinv(&[
            "sweep",
            "--config",
            &cfg,
            "--param",
            param,
            "--out",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(out.status.code(), Some(2), "{param}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(needle), "{param}: {e}");
        assert!(!csv.exists());
    }
    let out = stinv(&["sweep", "--config", &cfg, "--param", "l=normal(0.5,0.1)"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("samples"));
}

#[test]
fn figures_of_a_grid_and_of_a_monte_carlo_run() {
    let dir = scratch("sweep", "figures");
    let cfg = file(&dir, "c.toml", CART_POLE);
    let figs = dir.join("figs");
    let out = stinv(&[
        "sweep",
        "--config",
        &cfg,
        "--param",
        "m_p=0.08:0.12:3",
        "--param",
        "l=0.45,0.5",
        "--figures",
        figs.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mc = dir.join("mc");
    let out = stinv(&[
        "sweep",
        "--config",
        &cfg,
        "--param",
        "m_p=normal(0.1,0.005)",
        "--samples",
        "8",
        "--figures",
        mc.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // One figure per swept parameter of the grid; the histogram of the Monte Carlo run.
    for path in [
        figs.join("sweep_m_p.png"),
        figs.join("sweep_l.png"),
        mc.join("sweep_histogram.png"),
    ] {
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{}",
            path.display()
        );
        let svg = std::fs::read_to_string(path.with_extension("svg")).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("</svg>"),
            "{}",
            path.display()
        );
    }
    let svg = std::fs::read_to_string(figs.join("sweep_m_p.svg")).unwrap();
    assert!(svg.contains("against m_p") && svg.contains("6 variants"));
    assert!(std::fs::read_to_string(mc.join("sweep_histogram.svg"))
        .unwrap()
        .contains("count (variants)"));
    assert_eq!(std::fs::read_dir(&figs).unwrap().count(), 4);
}

#[test]
fn a_bad_figures_path_is_named_before_the_run() {
    let dir = scratch("sweep", "badfig");
    let cfg = file(&dir, "c.toml", CART_POLE);
    // A directory below an existing file cannot be made.
    let blocker = file(&dir, "a-file", "not a directory");
    let bad = format!("{blocker}/figs");
    let csv = dir.join("never.csv");
    let out = stinv(&[
        "sweep",
        "--config",
        &cfg,
        "--param",
        "m_p=0.1",
        "--figures",
        &bad,
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--figures") && e.contains(&bad), "{e}");
    assert!(!csv.exists(), "the sweep ran before the bad path was found");
}

#[test]
fn a_linear_plant_is_swept_over_its_coefficients() {
    // Open loop, the plant k G fed the inverse of G: max |e| = |1 - k| max |y_d| = |1 - k|.
    let dir = scratch("sweep", "linear");
    let cfg = file(
        &dir,
        "g.toml",
        "[system]\nkind = \"linear\"\nnum = [-1.0, 1.0]\nden = [1.0, 6.0, 11.0, 6.0]\n\
         [trajectory]\nkind = \"septic\"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n\
         [solver]\ntail_tol = 1e-10\n[controller]\ngains = [0.0, 0.0, 0.0]\n\
         [simulation]\nrtol = 1e-10\natol = 1e-12\n",
    );
    let csv = dir.join("g.csv");
    let out = stinv(&[
        "sweep",
        "--config",
        &cfg,
        "--param",
        "gain=0.9,1.25",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = read_csv(&csv);
    assert_eq!(header[1], "gain");
    for (row, k) in rows.iter().zip([0.9f64, 1.25]) {
        let e: f64 = row[2].parse().unwrap();
        assert!((e - (1.0 - k).abs()).abs() < 1e-8, "k = {k}: {e}");
        assert_eq!(row[8], "ok");
    }
    let out = stinv(&["sweep", "--config", &cfg, "--param", "m_p=0.1"]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("'m_p'") && e.contains("den[0..3]"), "{e}");
}
