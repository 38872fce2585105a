//! The exponential convolution (`Method::Modal`, the default for a continuous linear plant) on
//! a 60-state modal model, against a different method: the partial fractions of `1/G(s)`
//! applied to the septic in closed form. `1/G = c2 s^2 + c1 s + c0 + sum_i r_i / (s - z_i)`
//! with `c2, c1, c0` from the Markov parameters `C A^k B`, the residues `r_i = 1 / G'(z_i)`
//! from complex solves `(z_i I - A)^{-1} B` in the plant's own coordinates (no normal form),
//! and each `1/(s - z)` applied to the septic as the bounded solution of `x' = z x + y`
//! (polynomial particular solution `-sum_k y^(k) / z^(k+1)` on each piece, plus the
//! exponential that keeps it bounded: causal for `Re z < 0`, anti-causal for `Re z > 0`).
//! The same model with time in milliseconds and the input and output scaled by 1e+-6 gives the
//! same inverse, rescaled.

use nalgebra::{Complex, DMatrix, DVector};
use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::linear::{LinearPlant, StateSpace};
use stinv::reference::Trajectory;

type C64 = Complex<f64>;

/// Thirty lightly damped modes (`w_i = 0.8 (2i + 1)^1.5`, 2 % damping) with a non-collocated
/// sensor of mixed signs: 60 states, relative degree 2, zeros on both sides. `time` rescales
/// time, `input` the input's unit (`B` times it) and `output` the output's (`C` times it); the
/// benchmark `crates/core/benches/linear.rs` has it with `input = 1 / output`.
fn modal60(time: f64, input: f64, output: f64) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = 60;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DVector::<f64>::zeros(n);
    let mut c = DVector::<f64>::zeros(n);
    for i in 0..30 {
        let k = (2 * i + 1) as f64;
        let w = 0.8 * k * k.sqrt();
        let z = 0.02;
        a[(2 * i, 2 * i + 1)] = time;
        a[(2 * i + 1, 2 * i)] = -w * w * time;
        a[(2 * i + 1, 2 * i + 1)] = -2.0 * z * w * time;
        b[2 * i + 1] = time * input;
        c[2 * i] = output
            * if i % 4 == 1 {
                -0.8
            } else {
                1.0 / (1.0 + i as f64)
            };
    }
    (a, b, c)
}

fn plant(time: f64, input: f64, output: f64) -> LinearPlant {
    let (a, b, c) = modal60(time, input, output);
    LinearPlant::new(StateSpace::new(a, b, c, 0.0).unwrap()).unwrap()
}

/// The septic over `[1, 2]` s from 0 to 1 and its derivatives `0..=7` at `t` on the move.
fn septic(t: f64) -> [f64; 8] {
    let mut c = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
    let x = t - 1.0;
    let mut out = [0.0; 8];
    for o in out.iter_mut() {
        *o = c.iter().rev().fold(0.0, |acc, ci| acc * x + ci);
        c = std::array::from_fn(|i| {
            if i < 7 {
                c[i + 1] * (i + 1) as f64
            } else {
                0.0
            }
        });
    }
    out
}

/// The polynomial particular solution of `x' = z x + p` on the move at `t`.
fn particular(z: C64, t: f64) -> C64 {
    let d = septic(t);
    let mut acc = C64::new(0.0, 0.0);
    let mut zk = z;
    for dk in d {
        acc -= dk / zk;
        zk *= z;
    }
    acc
}

/// The bounded solution of `x' = z x + y` for the septic `y` (0 before 1 s, 1 after 2 s).
fn bounded(z: C64, t: f64) -> C64 {
    let rest = -C64::new(1.0, 0.0) / z;
    let (t0, tf) = (1.0, 2.0);
    if z.re < 0.0 {
        let on = |t: f64| particular(z, t) - (z * (t - t0)).exp() * particular(z, t0);
        if t <= t0 {
            C64::new(0.0, 0.0)
        } else if t <= tf {
            on(t)
        } else {
            rest + (z * (t - tf)).exp() * (on(tf) - rest)
        }
    } else {
        let on = |t: f64| particular(z, t) + (z * (t - tf)).exp() * (rest - particular(z, tf));
        if t >= tf {
            rest
        } else if t >= t0 {
            on(t)
        } else {
            (z * (t - t0)).exp() * on(t0)
        }
    }
}

/// `u_d(t)` by the partial fractions of `1/G` for the unscaled model.
fn truth(times: &[f64]) -> Vec<f64> {
    let (a, b, c) = modal60(1.0, 1.0, 1.0);
    let n = a.nrows();
    let markov = |k: u32| {
        let mut v = b.clone();
        for _ in 0..k {
            v = &a * v;
        }
        c.dot(&v)
    };
    let (m1, m2, m3) = (markov(1), markov(2), markov(3));
    assert!(markov(0) == 0.0 && m1 != 0.0, "relative degree 2");
    let (ra, rb) = (m2 / m1, m3 / m1);
    let (c2, c1, c0) = (1.0 / m1, -ra / m1, (ra * ra - rb) / m1);
    let ac = a.map(|v| C64::new(v, 0.0));
    let bc = b.map(|v| C64::new(v, 0.0));
    let cc = c.map(|v| C64::new(v, 0.0));
    let zeros = plant(1.0, 1.0, 1.0).zeros().unwrap();
    assert_eq!(zeros.len(), n - 2);
    let terms: Vec<(C64, C64)> = zeros
        .iter()
        .map(|e| {
            let z = C64::new(e.re, e.im);
            let m = DMatrix::<C64>::identity(n, n) * z - &ac;
            let lu = m.lu();
            let v = lu.solve(&bc).unwrap();
            let w = lu.solve(&v).unwrap();
            // z is a zero: G(z) = C v vanishes against |C| |v|.
            let g = cc.dot(&v);
            assert!(g.norm() < 1e-9 * cc.norm() * v.norm(), "G({z}) = {g}");
            (z, -C64::new(1.0, 0.0) / cc.dot(&w))
        })
        .collect();
    times
        .iter()
        .map(|&t| {
            let y = if t <= 1.0 {
                [0.0; 8]
            } else if t >= 2.0 {
                let mut y = [0.0; 8];
                y[0] = 1.0;
                y
            } else {
                septic(t)
            };
            let poly = c2 * y[2] + c1 * y[1] + c0 * y[0];
            let sum: C64 = terms.iter().map(|&(z, r)| r * bounded(z, t)).sum();
            assert!(sum.im.abs() < 1e-6 * sum.norm().max(1.0), "t = {t}: {sum}");
            poly + sum.re
        })
        .collect()
}

#[test]
fn sixty_states_match_the_partial_fractions_of_the_inverse() {
    let times: Vec<f64> = (0..=60).map(|k| 0.5 + 0.035 * k as f64).collect();
    let truth = truth(&times);
    let peak = truth.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(peak > 1.0, "peak {peak}");
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = invert(
        &plant(1.0, 1.0, 1.0),
        &traj,
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .unwrap();
    let mut worst = 0.0f64;
    for (t, u) in times.iter().zip(&truth) {
        let got = inv.eval(*t).unwrap().u;
        worst = worst.max((got - u).abs() / peak);
    }
    assert!(worst < 1e-8, "max error {worst:.3e} of the peak {peak}");
}

/// The same model with time in ms and us, and with the input and output units scaled by 1e+-6
/// (each alone, together and against each other): each
/// inverse (rescaled) against the same partial-fraction truth, to the same 1e-8 of its peak,
/// and against the unscaled inverse to 1e-9 (issue 22's scaling invariance).
#[test]
fn sixty_states_in_milliseconds_and_scaled_match_the_same_truth() {
    let times: Vec<f64> = (0..=30).map(|k| 0.5 + 0.07 * k as f64).collect();
    let truth = truth(&times);
    let peak = truth.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // The unscaled inverse itself: the scaled ones (rescaled) against it, with scalings by
    // powers of two and by one ulp beside the decimal ones.
    let base = invert(
        &plant(1.0, 1.0, 1.0),
        &Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .unwrap();
    let same: Vec<f64> = times.iter().map(|t| base.eval(*t).unwrap().u).collect();
    // (time unit in s, input unit, output unit): B times the input's unit, C and y_d times
    // the output's; u_d is then the unscaled one over the input's unit.
    let pow2 = 1048576.0;
    for (unit, input, output) in [
        (1e-3, 1.0, 1.0),
        (1e-6, 1.0, 1.0),
        (1.0, 1e-6, 1e6),
        (1.0, 1e6, 1e-6),
        (1.0, 1e6, 1.0),
        (1.0, 1e-6, 1.0),
        (1.0, 1.0, 1e6),
        (1.0, 1.0, 1e-6),
        (1.0, 1e6, 1e6),
        (1e-3, 1e-6, 1e6),
        (1.0, 1.0 / pow2, pow2),
        (1.0, pow2, 1.0 / pow2),
        (1.0, 1.0 / (1.0 + f64::EPSILON), 1.0 + f64::EPSILON),
    ] {
        let p = plant(unit, input, output);
        let tr = Trajectory::septic(1.0 / unit, 2.0 / unit, 0.0, output).unwrap();
        let opts = InversionOptions {
            check_dt: 1e-3 / unit,
            ..InversionOptions::default()
        };
        let inv = invert(&p, &tr, &opts, &mut NoObserver).unwrap();
        let mut worst = 0.0f64;
        for ((t, u), base) in times.iter().zip(&truth).zip(&same) {
            let got = inv.eval(t / unit).unwrap().u * input;
            assert!(
                (got - u).abs() < 1e-8 * peak,
                "unit {unit}, input {input}, output {output}, t = {t}: {got} vs {u}"
            );
            worst = worst.max((got - base).abs());
        }
        eprintln!(
            "unit {unit}, input {input}, output {output}: max |u - u_unscaled| = {:e} of the peak",
            worst / peak
        );
        // Issue 22: the same u_d, rescaled, to 1e-9 (measured: at most 2e-13, and 0 for
        // powers of two; the balancing sizes B and C by A, not by their units).
        assert!(
            worst < 1e-9 * peak,
            "unit {unit}, input {input}, output {output}: {:e} of the peak",
            worst / peak
        );
    }
}
