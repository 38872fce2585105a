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

/// The CSV's header and rows.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("the CSV");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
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
            "diverged"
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
    }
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
        ("k9=1", "k9"),
        ("m_p=0.1,-2", "-2"),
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
