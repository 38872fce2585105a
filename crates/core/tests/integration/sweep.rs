//! Sweeps against independent truths: a grid point is a single mismatched `simulate`, the
//! re-inverted variant is `simulate` of the variant as its own model, the rows do not depend on
//! the thread count or on chunking, Monte Carlo draws have their distributions' moments, and
//! every bad input is an error naming it before any run.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicUsize, Ordering};

use stinv::scenario::Scenario;
use stinv::sweep::{
    parse_param, variants_of, CancellableSweep, Distribution, Grid, MonteCarlo, NoSweepObserver,
    ParamSpec, RowStatus, Sweep, SweepError, VariantSet, MAX_VARIANTS,
};
use stinv::Config;

const CART_POLE: &str = r#"
[system]
kind = "cart-pole"
parameters = { m_c = 1.0, m_p = 0.1, l = 0.5 }
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.5
start = 0.0
height = 0.5
"#;

fn cart_pole() -> Config {
    Config::from_toml_str(CART_POLE).unwrap()
}

/// `simulate` of the configuration with `[plant] parameters` set (the single mismatched run).
fn simulate_with(overrides: &[(&str, f64)]) -> stinv::simulate::Metrics {
    let mut cfg = cart_pole();
    for (n, v) in overrides {
        cfg.plant.parameters.insert(n.to_string(), *v);
    }
    Scenario::from_config(&cfg)
        .unwrap()
        .run()
        .unwrap()
        .sim
        .metrics
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn a_grid_point_is_a_single_mismatched_simulate() {
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let grid = Grid::new(vec![
        ("m_p".into(), vec![0.1, 0.12]),
        ("l".into(), vec![0.5, 0.45]),
    ])
    .unwrap();
    let result = sweep.run(&grid.variants(), &NoSweepObserver).unwrap();
    assert_eq!(result.names, ["m_p", "l"]);
    // The documented order: the last parameter varies fastest.
    let expected = [[0.1, 0.5], [0.1, 0.45], [0.12, 0.5], [0.12, 0.45]];
    assert_eq!(result.rows.len(), 4);
    for (row, values) in result.rows.iter().zip(expected) {
        assert_eq!(row.values, values);
        let truth = simulate_with(&[("m_p", values[0]), ("l", values[1])]);
        let m = &row.metrics;
        for (a, b) in [
            (m.max_abs_error, truth.max_abs_error),
            (m.rms_error, truth.rms_error),
            (m.final_abs_error, truth.final_abs_error),
            (m.u_max, truth.u_max),
        ] {
            assert!(close(a, b), "variant {}: {a} vs {b}", row.index);
        }
        assert_eq!(m.diverged, truth.diverged);
    }
    // The nominal variant is the model itself: simulate without any override.
    let nominal = Scenario::from_config(&cart_pole()).unwrap().run().unwrap();
    assert!(close(
        result.rows[0].metrics.max_abs_error,
        nominal.sim.metrics.max_abs_error
    ));
}

#[test]
fn the_error_grows_with_the_mismatch_on_both_sides() {
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let (name, spec) = parse_param("m_p=0.08:0.12:5").unwrap();
    let set = variants_of(vec![(name, spec)], None, 0).unwrap();
    assert_eq!(
        set.rows().iter().map(|r| r[0]).collect::<Vec<_>>(),
        [0.08, 0.09, 0.1, 0.11, 0.12]
    );
    let r = sweep.run(&set, &NoSweepObserver).unwrap();
    let e: Vec<f64> = r.rows.iter().map(|r| r.metrics.max_abs_error).collect();
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    assert!(e[4] > e[3] && e[3] > e[2], "{e:?}");
}

#[test]
fn reinverting_is_simulate_of_the_variant_as_its_own_model() {
    let sweep = Sweep::new(cart_pole(), true).unwrap();
    let grid = Grid::new(vec![("m_p".into(), vec![0.08, 0.12])]).unwrap();
    let r = sweep.run(&grid.variants(), &NoSweepObserver).unwrap();
    let fixed = Sweep::new(cart_pole(), false)
        .unwrap()
        .run(&grid.variants(), &NoSweepObserver)
        .unwrap();
    for (row, other) in r.rows.iter().zip(&fixed.rows) {
        let mut cfg = cart_pole();
        cfg.system
            .parameters_mut()
            .expect("the cart-pole has parameters")
            .insert("m_p".into(), row.values[0]);
        let truth = Scenario::from_config(&cfg)
            .unwrap()
            .run()
            .unwrap()
            .sim
            .metrics;
        assert!(close(row.metrics.max_abs_error, truth.max_abs_error));
        assert!(close(row.metrics.rms_error, truth.rms_error));
        // The model error is gone: far below the nominal inverse's error on that plant.
        assert!(row.metrics.max_abs_error < 0.1 * other.metrics.max_abs_error);
    }
}

#[test]
fn rows_do_not_depend_on_threads_or_chunks() {
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let mc = MonteCarlo::new(
        vec![
            (
                "m_p".into(),
                Distribution::Normal {
                    mean: 0.1,
                    sd: 0.005,
                },
            ),
            ("l".into(), Distribution::Uniform { lo: 0.48, hi: 0.52 }),
        ],
        6,
        42,
    )
    .unwrap();
    let set = mc.variants();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sweep.run(&set, &NoSweepObserver).unwrap())
    };
    let one = on(1);
    let two = on(2);
    assert_eq!(one, two);
    let mut chunked = Vec::new();
    for range in [0..2, 2..5, 5..6] {
        let part = sweep.run(&set.chunk(range), &NoSweepObserver).unwrap();
        chunked.extend(part.rows);
    }
    assert_eq!(chunked, one.rows);
    assert_eq!(
        one.rows.iter().map(|r| r.index).collect::<Vec<_>>(),
        [0, 1, 2, 3, 4, 5]
    );
    // Reproducible from the seed; another seed draws other values.
    assert_eq!(mc.variants(), set);
    let other = MonteCarlo::new(
        vec![(
            "m_p".into(),
            Distribution::Normal {
                mean: 0.1,
                sd: 0.005,
            },
        )],
        6,
        43,
    )
    .unwrap();
    assert_ne!(other.variant(0)[0], set.rows()[0][0]);
}

/// Sample mean and standard deviation of column `j`.
fn moments(set: &VariantSet, j: usize) -> (f64, f64) {
    let n = set.len() as f64;
    let mean = set.rows().iter().map(|r| r[j]).sum::<f64>() / n;
    let var = set
        .rows()
        .iter()
        .map(|r| (r[j] - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn monte_carlo_draws_have_their_distributions_moments() {
    let n = 40_000;
    let (mu, sigma) = (-0.5f64, 0.3f64);
    let mc = MonteCarlo::new(
        vec![
            (
                "a".into(),
                Distribution::Normal {
                    mean: 0.1,
                    sd: 0.005,
                },
            ),
            ("b".into(), Distribution::Uniform { lo: 0.4, hi: 0.6 }),
            ("c".into(), Distribution::LogNormal { mu, sigma }),
        ],
        n,
        7,
    )
    .unwrap();
    let set = mc.variants();
    // Analytic moments; the sample mean is within 5 standard errors, the sample sd within 5 %.
    let ln_mean = (mu + sigma * sigma / 2.0).exp();
    let ln_sd = (((sigma * sigma).exp() - 1.0) * (2.0 * mu + sigma * sigma).exp()).sqrt();
    let truths = [(0.1, 0.005), (0.5, 0.2 / 12f64.sqrt()), (ln_mean, ln_sd)];
    for (j, (mean, sd)) in truths.into_iter().enumerate() {
        let (m, s) = moments(&set, j);
        assert!(
            (m - mean).abs() < 5.0 * sd / (n as f64).sqrt(),
            "{j}: mean {m} vs {mean}"
        );
        assert!((s / sd - 1.0).abs() < 0.05, "{j}: sd {s} vs {sd}");
    }
    assert!(set
        .rows()
        .iter()
        .all(|r| (0.4..0.6).contains(&r[1]) && r[2] > 0.0));
    // The normal draws: about 68.3 % within one sd (binomial sd 0.23 %).
    let within = set
        .rows()
        .iter()
        .filter(|r| (r[0] - 0.1).abs() < 0.005)
        .count() as f64
        / n as f64;
    assert!((within - 0.6827).abs() < 0.012, "{within}");
}

#[test]
fn progress_and_cancellation() {
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let set = Grid::new(vec![("m_p".into(), vec![0.09, 0.1, 0.11, 0.12])])
        .unwrap()
        .variants();
    let calls = AtomicUsize::new(0);
    let last = AtomicUsize::new(0);
    sweep
        .run(&set, &|done: usize, total: usize| {
            calls.fetch_add(1, Ordering::SeqCst);
            last.fetch_max(done, Ordering::SeqCst);
            assert_eq!(total, 4);
        })
        .unwrap();
    assert_eq!(calls.load(Ordering::SeqCst), 4);
    assert_eq!(last.load(Ordering::SeqCst), 4);
    let e = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            sweep.run(
                &set,
                &CancellableSweep(|done: usize, _total: usize| {
                    if done >= 2 {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                }),
            )
        })
        .unwrap_err();
    assert_eq!(e, SweepError::Cancelled { done: 2, total: 4 });
}

#[test]
fn bad_input_is_named_before_any_run() {
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let count = AtomicUsize::new(0);
    let counting = |_: usize, _: usize| {
        count.fetch_add(1, Ordering::SeqCst);
    };
    // An unknown parameter stops the sweep before any run (whatever its values), naming it
    // and the plant's parameters.
    let grid = Grid::new(vec![("m_p".into(), vec![0.1]), ("k9".into(), vec![1.0])]).unwrap();
    let e = sweep.run(&grid.variants(), &counting).unwrap_err();
    assert!(matches!(e, SweepError::UnknownParameter { .. }), "{e}");
    assert!(
        e.to_string().contains("'k9'") && e.to_string().contains("m_c"),
        "{e}"
    );
    assert_eq!(count.load(Ordering::SeqCst), 0);
    // The pre-flight check names an invalid value at the end of the list, without running.
    let grid = Grid::new(vec![("m_p".into(), vec![0.1, -1.0])]).unwrap();
    let e = sweep.check(&grid.variants()).unwrap_err();
    assert!(matches!(e, SweepError::Variant { index: 1, .. }), "{e}");
    assert!(e.to_string().contains("-1"), "{e}");
    let e = Grid::new(vec![("m_p".into(), vec![])]).unwrap_err();
    assert_eq!(e, SweepError::EmptyValues { name: "m_p".into() });
    let e = Grid::new(vec![]).unwrap_err();
    assert_eq!(e, SweepError::NoParameters);
    let big = (0..1000).map(f64::from).collect::<Vec<_>>();
    let e = Grid::new(vec![
        ("a".into(), big.clone()),
        ("b".into(), big.clone()),
        ("c".into(), big),
    ])
    .unwrap_err();
    assert_eq!(
        e,
        SweepError::TooMany {
            count: 1_000_000_000,
            max: MAX_VARIANTS
        }
    );
    let e = MonteCarlo::new(
        vec![(
            "l".into(),
            Distribution::Normal {
                mean: 0.5,
                sd: -0.1,
            },
        )],
        10,
        1,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("normal(0.5, -0.1)") && e.to_string().contains("'l'"),
        "{e}"
    );
    let e = MonteCarlo::new(
        vec![("l".into(), Distribution::Uniform { lo: 0.6, hi: 0.4 })],
        10,
        1,
    )
    .unwrap_err();
    assert!(e.to_string().contains("uniform(0.6, 0.4)"), "{e}");
    let e = MonteCarlo::new(
        vec![("l".into(), Distribution::Uniform { lo: 0.4, hi: 0.6 })],
        0,
        1,
    )
    .unwrap_err();
    assert_eq!(e, SweepError::NoSamples { samples: 0 });
    // (A discrete linear plant is swept too: sweep_discrete.rs.)
    // Lists mixed with distributions, samples for a grid, distributions without samples.
    let normal = ParamSpec::Distribution(Distribution::Normal {
        mean: 0.1,
        sd: 0.01,
    });
    let e = variants_of(
        vec![
            ("m_p".into(), normal.clone()),
            ("l".into(), ParamSpec::Values(vec![0.5])),
        ],
        Some(5),
        1,
    )
    .unwrap_err();
    assert!(e.to_string().contains("'l'"), "{e}");
    let e = variants_of(vec![("l".into(), ParamSpec::Values(vec![0.5]))], Some(5), 1).unwrap_err();
    assert!(e.to_string().contains("samples"), "{e}");
    let e = variants_of(vec![("m_p".into(), normal)], None, 1).unwrap_err();
    assert_eq!(e, SweepError::NoSamples { samples: 0 });
}

/// The rows of `result` without the failed ones must equal `clean`'s, field by field.
fn assert_same_rows(got: &[stinv::sweep::SweepRow], clean: &[stinv::sweep::SweepRow]) {
    assert_eq!(got.len(), clean.len());
    for (a, b) in got.iter().zip(clean) {
        assert_eq!(a.values, b.values);
        assert_eq!(a.metrics, b.metrics, "variant {}", a.index);
        assert_eq!(a.status, b.status);
        assert_eq!(a.message, "");
    }
}

#[test]
fn a_failed_variant_is_a_row_and_the_others_are_untouched() {
    // A negative pole mass and a zero rod length: the cart-pole refuses both by name.
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let with_bad = Grid::new(vec![("m_p".into(), vec![0.09, -0.05, 0.11, 0.12])]).unwrap();
    let without = Grid::new(vec![("m_p".into(), vec![0.09, 0.11, 0.12])]).unwrap();
    let on_threads = |threads: usize, set: &VariantSet| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sweep.run(set, &NoSweepObserver).unwrap())
    };
    let clean = on_threads(2, &without.variants());
    for threads in [1, 2] {
        let r = on_threads(threads, &with_bad.variants());
        assert_eq!(r.rows.len(), 4);
        let bad = &r.rows[1];
        assert_eq!(bad.index, 1);
        assert_eq!(bad.values, [-0.05]);
        assert_eq!(bad.status, RowStatus::Failed);
        // The message names the variant, the parameter and the refused value.
        for needle in ["variant 1", "m_p = -0.05", "m_p"] {
            assert!(bad.message.contains(needle), "{needle}: {}", bad.message);
        }
        let m = &bad.metrics;
        assert!(
            [
                m.max_abs_error,
                m.rms_error,
                m.final_abs_error,
                m.u_max,
                m.max_internal
            ]
            .iter()
            .all(|v| v.is_nan()),
            "{m:?}"
        );
        assert!(!m.diverged && m.diverged_at.is_none());
        // Every other row is the sweep without the bad value, bit for bit; their indices are
        // their positions in the sweep.
        let good: Vec<_> = r
            .rows
            .iter()
            .filter(|r| r.status != RowStatus::Failed)
            .cloned()
            .collect();
        assert_eq!(good.iter().map(|r| r.index).collect::<Vec<_>>(), [0, 2, 3]);
        assert_same_rows(&good, &clean.rows);
        assert!(good.iter().all(|r| r.status == RowStatus::Ok));
    }
    // A row's status follows its metrics; a single mismatched simulate is the truth.
    let truth = simulate_with(&[("m_p", 0.11)]);
    assert!(close(
        clean.rows[1].metrics.max_abs_error,
        truth.max_abs_error
    ));
}

#[test]
fn a_failed_reinversion_is_a_row() {
    // Re-inverting every variant: without gravity the cart-pole's zero dynamics (the pole
    // seen from the cart) are a double integrator, not hyperbolic, so that variant's inverse
    // fails; it fails alone, with its own message, and the other re-inverted rows are those of
    // the sweep without it.
    let sweep = Sweep::new(cart_pole(), true).unwrap();
    let r = sweep
        .run(
            &Grid::new(vec![("g".into(), vec![9.0, 0.0, 10.0])])
                .unwrap()
                .variants(),
            &NoSweepObserver,
        )
        .unwrap();
    let clean = sweep
        .run(
            &Grid::new(vec![("g".into(), vec![9.0, 10.0])])
                .unwrap()
                .variants(),
            &NoSweepObserver,
        )
        .unwrap();
    assert_eq!(
        r.rows.iter().map(|r| r.status).collect::<Vec<_>>(),
        [RowStatus::Ok, RowStatus::Failed, RowStatus::Ok]
    );
    assert!(
        r.rows[1].message.contains("variant 1 (g = 0)"),
        "{}",
        r.rows[1].message
    );
    assert_same_rows(&[r.rows[0].clone(), r.rows[2].clone()], &clean.rows);
}

/// `G = (1 - s)/((s+1)(s+2)(s+3))`, a septic move of 1 over [1, 2] s, open loop.
const LINEAR_OPEN_LOOP: &str = r#"
[system]
kind = "linear"
num = [-1.0, 1.0]
den = [1.0, 6.0, 11.0, 6.0]
[trajectory]
kind = "septic"
t0 = 1.0
tf = 2.0
height = 1.0
[solver]
tail_tol = 1e-10
[controller]
gains = [0.0, 0.0, 0.0]
[simulation]
rtol = 1e-10
atol = 1e-12
"#;

#[test]
fn a_gain_mismatch_of_a_linear_plant_scales_the_output() {
    // Open loop, the plant k G fed the inverse of G: y = k G u_d = k y_d (the same states, the
    // output scaled), so e = (k - 1) y_d pointwise: max |e| = |1 - k| max |y_d| = |1 - k|, and
    // at the end, at rest at 1, |e| = |1 - k| too.
    let cfg = Config::from_toml_str(LINEAR_OPEN_LOOP).unwrap();
    let sweep = Sweep::new(cfg, false).unwrap();
    let ks = [0.8, 0.95, 1.0, 1.1, 1.5];
    let r = sweep
        .run(
            &Grid::new(vec![("gain".into(), ks.to_vec())])
                .unwrap()
                .variants(),
            &NoSweepObserver,
        )
        .unwrap();
    for (row, k) in r.rows.iter().zip(ks) {
        assert_eq!(row.status, RowStatus::Ok);
        let m = &row.metrics;
        let want = (1.0 - k).abs();
        // What is left: the inverse's tails cut at 1e-10 and the integration.
        let tol = 1e-8;
        assert!(
            (m.max_abs_error - want).abs() < tol,
            "k = {k}: {}",
            m.max_abs_error
        );
        assert!(
            (m.final_abs_error - want).abs() < tol,
            "k = {k}: {}",
            m.final_abs_error
        );
    }
    // A coefficient of the denominator: den[3] = 6 is the nominal; a variant re-inverted is
    // `simulate` of that plant as its own model; an unknown coefficient is named with the
    // ones the plant has; a variant making an invalid plant (a zero gain: no numerator) is a
    // failed row.
    let cfg = Config::from_toml_str(LINEAR_OPEN_LOOP).unwrap();
    let reinverted = Sweep::new(cfg.clone(), true).unwrap();
    let set = Grid::new(vec![("den[3]".into(), vec![6.6])])
        .unwrap()
        .variants();
    let got = reinverted.run(&set, &NoSweepObserver).unwrap();
    let own = Config::from_toml_str(&LINEAR_OPEN_LOOP.replace("11.0, 6.0]", "11.0, 6.6]")).unwrap();
    let truth = Scenario::from_config(&own)
        .unwrap()
        .run()
        .unwrap()
        .sim
        .metrics;
    assert!(close(
        got.rows[0].metrics.max_abs_error,
        truth.max_abs_error
    ));
    assert!(close(got.rows[0].metrics.rms_error, truth.rms_error));
    let nominal_inverse = sweep.run(&set, &NoSweepObserver).unwrap();
    assert!(nominal_inverse.rows[0].metrics.max_abs_error > 1e3 * truth.max_abs_error);
    let e = sweep
        .run(
            &Grid::new(vec![("den[4]".into(), vec![1.0])])
                .unwrap()
                .variants(),
            &NoSweepObserver,
        )
        .unwrap_err();
    assert!(
        e.to_string().contains("'den[4]'") && e.to_string().contains("den[0..3]"),
        "{e}"
    );
    let r = sweep
        .run(
            &Grid::new(vec![("gain".into(), vec![0.0, 1.0])])
                .unwrap()
                .variants(),
            &NoSweepObserver,
        )
        .unwrap();
    assert_eq!(r.rows[0].status, RowStatus::Failed, "{:?}", r.rows[0]);
    assert!(
        r.rows[0].message.contains("gain = 0"),
        "{}",
        r.rows[0].message
    );
    assert_eq!(r.rows[1].status, RowStatus::Ok);
}

#[test]
fn parameter_specifications_parse_or_name_the_text() {
    assert_eq!(
        parse_param("m_p=0.08:0.12:3").unwrap(),
        ("m_p".into(), ParamSpec::Values(vec![0.08, 0.1, 0.12]))
    );
    assert_eq!(
        parse_param("l = 0.4, 0.5").unwrap(),
        ("l".into(), ParamSpec::Values(vec![0.4, 0.5]))
    );
    assert_eq!(
        parse_param("l=normal(0.5,0.01)").unwrap(),
        (
            "l".into(),
            ParamSpec::Distribution(Distribution::Normal {
                mean: 0.5,
                sd: 0.01
            })
        )
    );
    assert_eq!(
        parse_param("g=LogNormal(2, 0.1)").unwrap().1,
        ParamSpec::Distribution(Distribution::LogNormal {
            mu: 2.0,
            sigma: 0.1
        })
    );
    for (text, needle) in [
        ("m_p", "name=values"),
        ("=1", "name is empty"),
        ("m_p=", "no values"),
        ("m_p=abc", "'abc' is not a number"),
        ("m_p=0.1:0.2", "lo:hi:n"),
        ("m_p=0.1:0.2:0", "at least 1"),
        ("m_p=0.1:0.2:x", "'x'"),
        ("m_p=nan", "not finite"),
        ("l=gamma(1,2)", "unknown distribution 'gamma'"),
        ("l=normal(1)", "2 arguments"),
        ("l=normal(1,2", "')'"),
        ("l=normal(1,-2)", "sd must be >= 0"),
        ("l=uniform(2,1)", "lo must be <= hi"),
    ] {
        let e = parse_param(text).unwrap_err().to_string();
        assert!(e.contains(needle), "{text}: {e}");
        if !text.contains("-2") && !text.contains("2,1") {
            assert!(e.contains(text.trim()), "{text}: {e}");
        }
    }
}

#[test]
fn splitmix64_reference_values() {
    use stinv::sweep::rng::SplitMix64;
    // The first outputs of SplitMix64 seeded with 0 (the reference sequence of Vigna's
    // splitmix64.c).
    let mut g = SplitMix64::new(0);
    assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
    assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
    for _ in 0..10_000 {
        let u = g.next_f64();
        assert!((0.0..1.0).contains(&u), "{u}");
    }
    let a = SplitMix64::for_variant(1, 0).next_u64();
    let b = SplitMix64::for_variant(1, 1).next_u64();
    let c = SplitMix64::for_variant(2, 0).next_u64();
    assert!(a != b && a != c && b != c);
}

#[test]
fn a_row_is_exactly_the_recorded_simulate() {
    // The sweep shares the run's options and the LQR design (computed once on the nominal
    // model) and keeps no record of the output grid: the metrics are those of `simulate` with
    // every vector kept and the design made per run, bit for bit.
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let grid = Grid::new(vec![("m_p".into(), vec![0.095, 0.12])]).unwrap();
    let result = sweep.run(&grid.variants(), &NoSweepObserver).unwrap();
    for row in &result.rows {
        let truth = simulate_with(&[("m_p", row.values[0])]);
        assert_eq!(row.metrics, truth, "variant {}", row.index);
    }
    // The same with gains given (no LQR).
    let text = format!("{CART_POLE}[controller]\ngains = [-2.0, 30.0, -3.0, 5.0]\n");
    let sweep = Sweep::new(Config::from_toml_str(&text).unwrap(), false).unwrap();
    let result = sweep.run(&grid.variants(), &NoSweepObserver).unwrap();
    for row in &result.rows {
        let mut cfg = Config::from_toml_str(&text).unwrap();
        cfg.plant.parameters.insert("m_p".into(), row.values[0]);
        let truth = Scenario::from_config(&cfg).unwrap().run().unwrap().sim;
        assert!(!truth.t.is_empty(), "simulate keeps its record");
        assert_eq!(row.metrics, truth.metrics, "variant {}", row.index);
    }
}

#[test]
fn what_every_variant_shares_stops_the_sweep_before_any_run() {
    // Gains, LQR weights and an initial state of the wrong length for the 4-state cart-pole
    // would fail every variant alike: the sweep refuses them at once, naming the lengths
    // (not 1,000 failed rows).
    for (extra, got) in [
        ("[controller]\ngains = [1.0, 2.0]\n", "2"),
        ("[controller.lqr]\nq = [1.0, 1.0, 1.0]\n", "3"),
        ("[simulation]\nx0 = [0.0, 0.0, 0.0, 0.0, 0.0]\n", "5"),
    ] {
        let cfg = Config::from_toml_str(&format!("{CART_POLE}{extra}")).unwrap();
        for reinvert in [false, true] {
            let e = Sweep::new(cfg.clone(), reinvert).unwrap_err();
            assert!(matches!(e, SweepError::Setup(_)), "{extra}: {e}");
            let text = e.to_string();
            assert!(
                text.contains("every variant") && text.contains(got) && text.contains('4'),
                "{extra}: {text}"
            );
        }
    }
    // A bad value of one variant stays that variant's failed row.
    let sweep = Sweep::new(cart_pole(), false).unwrap();
    let grid = Grid::new(vec![("l".into(), vec![0.5, -0.5])]).unwrap();
    let r = sweep.run(&grid.variants(), &NoSweepObserver).unwrap();
    assert_eq!(r.rows[0].status, RowStatus::Ok);
    assert_eq!(r.rows[1].status, RowStatus::Failed);
    assert!(
        r.rows[1].message.contains("l = -0.5"),
        "{}",
        r.rows[1].message
    );
}

#[test]
fn a_vanishing_leading_denominator_coefficient_is_a_failed_row() {
    // den = [0, 6, 11, 6] would be built as a second-order plant (the leading zero dropped):
    // not a variant of the third-order model. Its row fails naming den[0] and both orders; a
    // small non-zero den[0] keeps the order and runs.
    let cfg = Config::from_toml_str(LINEAR_OPEN_LOOP).unwrap();
    for reinvert in [false, true] {
        let sweep = Sweep::new(cfg.clone(), reinvert).unwrap();
        let set = Grid::new(vec![("den[0]".into(), vec![0.0, 1.0, 1.05])])
            .unwrap()
            .variants();
        let r = sweep.run(&set, &NoSweepObserver).unwrap();
        assert_eq!(r.rows[0].status, RowStatus::Failed, "{:?}", r.rows[0]);
        let m = &r.rows[0].message;
        assert!(
            m.contains("den[0] = 0") && m.contains("order 2, not 3"),
            "{m}"
        );
        assert!(r.rows[0].metrics.max_abs_error.is_nan());
        assert_eq!(r.rows[1].status, RowStatus::Ok);
        assert_eq!(r.rows[2].status, RowStatus::Ok);
        let e = sweep.check(&set).unwrap_err();
        assert!(matches!(e, SweepError::Order { index: 0, .. }), "{e}");
    }
}

#[test]
fn the_shared_table_holds_the_inverse_values_at_the_grid_times_only() {
    // The sweep samples the nominal inverse once at the output grid and every run reads the
    // table there: the numbers must be the inverse's own at those times (here evaluated
    // apart, every 97th time, with another cursor), and no value anywhere else (the runs
    // evaluate the inverse between the grid times). End to end, a row is the recorded
    // `simulate` bit for bit (`a_row_is_exactly_the_recorded_simulate`).
    use stinv::inversion::{uniform_grid, NoObserver};
    use stinv::simulate::FeedforwardTable;
    let scenario = Scenario::from_config(&cart_pole()).unwrap();
    let inv = scenario
        .model
        .invert(&scenario.trajectory, &scenario.solver, &mut NoObserver)
        .unwrap();
    let opts = scenario.sim_options().unwrap();
    let grid = uniform_grid(opts.t_start, opts.t_end, opts.dt).unwrap();
    let table = FeedforwardTable::sample(inv.as_ref(), &grid).unwrap();
    assert_eq!(table.times(), &grid[..]);
    assert_eq!(table.states(), 4);
    let mut seen = 0;
    inv.visit_rows(&mut grid.iter().copied().step_by(97), &mut |row| {
        let (x, u) = table.lookup(row.t).unwrap();
        assert_eq!(x, &row.x[..], "t = {}", row.t);
        assert_eq!(u, row.u, "t = {}", row.t);
        seen += 1;
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(seen, grid.len().div_ceil(97));
    assert!(table.lookup(grid[10] + 0.25 * opts.dt).is_none());
    assert!(table.lookup(grid[0] - 1.0).is_none());
    assert!(table.lookup(f64::NAN).is_none());
    // Times out of order are refused, naming the first one.
    let e = FeedforwardTable::sample(inv.as_ref(), &[1.0, 0.5]).unwrap_err();
    assert!(e.to_string().contains("0.5"), "{e}");
}
