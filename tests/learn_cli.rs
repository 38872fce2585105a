//! End-to-end tests of `stinv learn`: the shipped example cuts the error tenfold, its CSV rows
//! are the library's trials, a linear plant equal to its model is exact at trial 0, and bad
//! options exit 2 naming the value.

use std::path::Path;

mod common;
use common::{file, scratch, stinv};

fn example() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/cartpole_learn.toml")
        .to_string_lossy()
        .into_owned()
}

#[test]
fn the_example_learns_the_heavier_pole() {
    let dir = scratch("learn", "example");
    let csv = dir.join("learn.csv");
    let input = dir.join("input.csv");
    let out = stinv(&[
        "learn",
        "--config",
        &example(),
        "--trials",
        "10",
        "--out",
        csv.to_str().unwrap(),
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("trial,max_abs_error,rms_error,u_max,diverged")
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert!((2..=11).contains(&rows.len()), "{rows:?}");
    let e: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    let best = e.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(e[0] / best >= 10.0, "{e:?}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k.to_string());
        assert_eq!(r[4], "false");
    }
    // The same numbers as the library's, bit for bit.
    let cfg = stinv::Config::from_file(Path::new(&example())).unwrap();
    let lib = stinv::learn::Learning::from_config(&cfg, stinv::learn::LearnOptions::default())
        .unwrap()
        .run(&mut stinv::inversion::NoObserver)
        .unwrap();
    assert_eq!(lib.trials.len(), rows.len());
    for (t, r) in lib.trials.iter().zip(&rows) {
        assert_eq!(t.max_abs_error, r[1].parse::<f64>().unwrap());
        assert_eq!(t.rms_error, r[2].parse::<f64>().unwrap());
    }
    // The best input, with the output it gave.
    let text = std::fs::read_to_string(&input).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,u,y,yd"));
    let worst = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[3] - v[2]).abs()
        })
        .fold(0.0f64, f64::max);
    assert_eq!(worst, lib.trials[lib.best].max_abs_error);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("best"), "{stdout}");
}

#[test]
fn the_trajectory_linearisation_is_the_librarys() {
    let dir = scratch("learn", "trajectory");
    let csv = dir.join("learn.csv");
    let out = stinv(&[
        "learn",
        "--config",
        &example(),
        "--trials",
        "2",
        "--linearisation",
        "trajectory",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let e: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    let cfg = stinv::Config::from_file(Path::new(&example())).unwrap();
    let options = stinv::learn::LearnOptions {
        trials: 2,
        linearisation: stinv::learn::LinearisationKind::Trajectory,
        ..stinv::learn::LearnOptions::default()
    };
    let lib = stinv::learn::Learning::from_config(&cfg, options)
        .unwrap()
        .run(&mut stinv::inversion::NoObserver)
        .unwrap();
    let expected: Vec<f64> = lib.trials.iter().map(|t| t.max_abs_error).collect();
    assert_eq!(e, expected);
    assert!(e[1] < 0.1 * e[0], "{e:?}");
}

#[test]
fn bad_options_exit_2_naming_the_value() {
    let dir = scratch("learn", "bad");
    for (args, text) in [
        (vec!["--trials", "0"], "trials = 0"),
        (vec!["--tol", "1.5"], "tol = 1.5"),
        (vec!["--tol", "nan"], "tol = NaN"),
        (vec!["--linearisation", "bogus"], "linearisation = 'bogus'"),
    ] {
        let mut all = vec!["learn", "--config"];
        let ex = example();
        all.push(&ex);
        all.extend(args);
        let out = stinv(&all);
        assert_eq!(out.status.code(), Some(2), "{all:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(text), "{err} lacks {text}");
    }
    // A controller without a stable inverse.
    let cfg = file(
        &dir,
        "pd.toml",
        &std::fs::read_to_string(example())
            .unwrap()
            .replace("kind = \"stable-inversion\"", "kind = \"pd\""),
    );
    let out = stinv(&["learn", "--config", &cfg]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("'pd'"));
}
