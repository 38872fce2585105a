//! Sweeps of discrete linear plants against independent truths: an output gain `k` on the
//! plant fed the model's inverse leaves `e = (1 - k) y_d` at every sample, open loop and with
//! state feedback alike (the states follow the model's exactly, only the output is scaled), so
//! `max |e| = |1 - k| max |y_d|`; the nominal variant's row is `simulate` of the model; the
//! error grows with a denominator coefficient's mismatch on both sides; a re-inverted variant
//! is that plant's own `simulate`. A MIMO plant is refused with an error naming it: no closed
//! loop takes one.

use stinv::scenario::DiscreteScenario;
use stinv::sweep::{Grid, NoSweepObserver, RowStatus, Sweep, VariantSet};
use stinv::Config;

/// `G(z) = (z - 1.5) / ((z - 0.5)(z - 0.8))` at `dt = 0.01` (a zero outside the unit circle:
/// non-minimum phase), a septic move of 1 over `[1, 2]` s.
const DISCRETE_TF: &str = r#"
[system]
kind = "linear"
num = [1.0, -1.5]
den = [1.0, -1.3, 0.4]
dt = 0.01
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.0
height = 1.0
[solver]
tail_tol = 1e-12
"#;

/// The same as a state space (controllable form of the transfer function above), with gains.
const DISCRETE_SS: &str = r#"
[system]
kind = "linear"
A = [[0.0, 1.0], [-0.4, 1.3]]
B = [0.0, 1.0]
C = [-1.5, 1.0]
dt = 0.01
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.0
height = 1.0
[solver]
tail_tol = 1e-12
[controller]
gains = [0.05, 0.1]
"#;

fn grid(name: &str, values: &[f64]) -> VariantSet {
    Grid::new(vec![(name.into(), values.to_vec())])
        .unwrap()
        .variants()
}

/// `max |y_d|` over the samples of the model's simulate (its span).
fn max_yd(cfg: &Config) -> f64 {
    let run = DiscreteScenario::from_config(cfg)
        .unwrap()
        .unwrap()
        .simulate()
        .unwrap();
    run.yd.iter().fold(0.0f64, |m, y| m.max(y.abs()))
}

#[test]
fn an_output_gain_mismatch_leaves_one_minus_k_of_the_reference() {
    for text in [DISCRETE_TF, DISCRETE_SS] {
        let cfg = Config::from_toml_str(text).unwrap();
        let peak = max_yd(&cfg);
        assert!((peak - 1.0).abs() < 1e-12, "{peak}");
        let sweep = Sweep::new(cfg.clone(), false).unwrap();
        let ks = [0.8, 0.95, 1.0, 1.1, 1.5];
        let r = sweep.run(&grid("gain", &ks), &NoSweepObserver).unwrap();
        for (row, k) in r.rows.iter().zip(ks) {
            assert_eq!(row.status, RowStatus::Ok, "{row:?}");
            let want = (1.0 - k).abs() * peak;
            let m = &row.metrics;
            // What is left: the inverse's tails, cut at 1e-12.
            assert!(
                (m.max_abs_error - want).abs() < 1e-9,
                "k = {k}: {} vs {want}",
                m.max_abs_error
            );
            assert!((m.final_abs_error - (1.0 - k).abs()).abs() < 1e-9, "{m:?}");
            assert!(!m.diverged);
        }
        // The nominal variant is the model's simulate, bit for bit.
        let own = DiscreteScenario::from_config(&cfg)
            .unwrap()
            .unwrap()
            .simulate()
            .unwrap();
        assert_eq!(r.rows[2].metrics.max_abs_error, own.max_error);
        assert_eq!(r.rows[2].metrics.rms_error, own.rms_error);
        assert_eq!(r.rows[2].metrics.u_max, own.u_max);
    }
}

#[test]
fn a_denominator_mismatch_grows_on_both_sides_and_reinverting_removes_it() {
    let cfg = Config::from_toml_str(DISCRETE_TF).unwrap();
    let values = [0.36, 0.38, 0.4, 0.42, 0.44];
    let sweep = Sweep::new(cfg.clone(), false).unwrap();
    let r = sweep
        .run(&grid("den[2]", &values), &NoSweepObserver)
        .unwrap();
    let e: Vec<f64> = r.rows.iter().map(|r| r.metrics.max_abs_error).collect();
    assert!(e[2] < 1e-9, "{e:?}");
    assert!(
        e[0] > e[1] && e[1] > e[2] && e[2] < e[3] && e[3] < e[4],
        "{e:?}"
    );
    // Re-inverted, a variant is that plant's own simulate (model = plant): exact again.
    let reinverted = Sweep::new(cfg, true).unwrap();
    let set = grid("den[2]", &[0.44]);
    let got = reinverted.run(&set, &NoSweepObserver).unwrap();
    let own = Config::from_toml_str(&DISCRETE_TF.replace("-1.3, 0.4]", "-1.3, 0.44]")).unwrap();
    let truth = DiscreteScenario::from_config(&own)
        .unwrap()
        .unwrap()
        .simulate()
        .unwrap();
    assert_eq!(got.rows[0].metrics.max_abs_error, truth.max_error);
    assert!(
        truth.max_error < 1e-9 && e[4] > 1e-3,
        "{} {}",
        truth.max_error,
        e[4]
    );
    // A variant the plant refuses is a failed row naming it; the others run.
    let r = sweep
        .run(&grid("gain", &[0.0, 1.0]), &NoSweepObserver)
        .unwrap();
    assert_eq!(r.rows[0].status, RowStatus::Failed, "{:?}", r.rows[0]);
    assert!(
        r.rows[0].message.contains("gain = 0"),
        "{}",
        r.rows[0].message
    );
    assert_eq!(r.rows[1].status, RowStatus::Ok);
    // An unknown coefficient is named with the ones the plant has.
    let e = sweep
        .run(&grid("den[3]", &[1.0]), &NoSweepObserver)
        .unwrap_err();
    assert!(e.to_string().contains("'den[3]'"), "{e}");
}

#[test]
fn a_mimo_plant_is_refused_naming_it() {
    let text = r#"
[system]
kind = "linear"
A = [[-1.0, 0.0], [0.0, -3.0]]
B = [[1.0, 0.0], [0.0, 2.0]]
C = [[1.0, 1.0], [1.0, -1.0]]
[[trajectory]]
kind = "septic"
t0 = 1.0
tf = 2.0
height = 1.0
[[trajectory]]
kind = "septic"
t0 = 1.0
tf = 2.0
height = 0.0
"#;
    for text in [
        text.to_string(),
        text.replace("[system]\n", "[system]\ndt = 0.01\n"),
    ] {
        let e = Config::from_toml_str(&text)
            .map_err(|e| e.to_string())
            .and_then(|cfg| {
                Sweep::new(cfg, false)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            })
            .unwrap_err();
        assert!(e.contains("2 inputs") && e.contains("single-input"), "{e}");
    }
}

#[test]
fn gains_of_the_wrong_length_stop_the_sweep_before_any_variant() {
    let text = DISCRETE_SS.replace("gains = [0.05, 0.1]", "gains = [0.05, 0.1, 0.2]");
    let cfg = Config::from_toml_str(&text).unwrap();
    let e = Sweep::new(cfg, false).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("gains (length)") && e.contains('3'), "{e}");
}
