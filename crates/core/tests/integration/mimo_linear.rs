//! Square linear plants with two inputs and two outputs against truths that share no code with
//! the solver: the partial fractions of `G(s)^{-1}` worked out by hand and applied to a septic
//! polynomial written out here (integrals of `e^{-tau} p(tau)` in closed form), the static gain
//! by hand, a forward simulation of the plant fed the inverse, and the refusals by message.

use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
use stinv::plants::linear::LinearError;
use stinv::reference::RestToRest;
use stinv::InversionOptions;

/// `G = [[1/(s+1), 2/(s+3)], [1/(s+1), 1/(s+1)]]` realised by `A = diag(-1, -3, -1)`.
fn two_by_two() -> MimoStateSpace {
    MimoStateSpace::from_rows(
        &[
            vec![-1.0, 0.0, 0.0],
            vec![0.0, -3.0, 0.0],
            vec![0.0, 0.0, -1.0],
        ],
        &[vec![1.0, 0.0], vec![0.0, 2.0], vec![0.0, 1.0]],
        &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[],
    )
    .unwrap()
}

/// The septic rest-to-rest polynomial from 0 to `h` over `[t0, t0 + len]` as coefficients in
/// `t` (ascending), by expanding `h s^4 (35 - 84 s + 70 s^2 - 20 s^3)`, `s = (t - t0) / len`.
fn septic_coefficients(t0: f64, len: f64, h: f64) -> Vec<f64> {
    // Coefficients in s, ascending: 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7.
    let in_s = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
    // s^k = ((t - t0)/len)^k, expanded by the binomial theorem.
    let mut out = vec![0.0; 8];
    for (k, &c) in in_s.iter().enumerate() {
        for (j, slot) in out.iter_mut().enumerate().take(k + 1) {
            let binom = (1..=j).fold(1.0, |acc, i| acc * (k - j + i) as f64 / i as f64);
            *slot += h * c * binom * (-t0).powi((k - j) as i32) / len.powi(k as i32);
        }
    }
    out
}

fn eval(p: &[f64], t: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, c| acc * t + c)
}

fn derivative(p: &[f64]) -> Vec<f64> {
    p.iter()
        .enumerate()
        .skip(1)
        .map(|(k, c)| c * k as f64)
        .collect()
}

/// `int_t^inf e^{t - tau} y(tau) d tau` for the septic `y` (0 before `t0`, 1 after `tf`):
/// `int e^{-tau} p = -e^{-tau} (p + p' + p'' + ..)` on the polynomial piece.
fn anticausal(t: f64, p: &[f64], t0: f64, tf: f64) -> f64 {
    let big_p = |tau: f64| {
        let mut sum = 0.0;
        let mut q = p.to_vec();
        while !q.is_empty() {
            sum += eval(&q, tau);
            q = derivative(&q);
        }
        sum
    };
    let after = (t - t.max(tf)).exp(); // int_{max(t, tf)}^inf e^{t - tau} d tau
    let a = t.max(t0);
    let piece = if a < tf {
        (t - a).exp() * big_p(a) - (t - tf).exp() * big_p(tf)
    } else {
        0.0
    };
    after + piece
}

/// `det G = (1 - s) / ((s+1)^2 (s+3))` and `G^{-1} = [[(s+1)(s+3), -2 (s+1)^2],
/// [-(s+1)(s+3), (s+1)(s+3)]] / (1 - s)`. With `y_2 = 0`: `u_1 = -u_2 =
/// (s+1)(s+3)/(1-s) y_1 = (-(s + 5) - 8/(s - 1)) y_1`, and the bounded (anti-causal) inverse of
/// `1/(s - 1)` is `-int_t^inf e^{t - tau} y(tau) d tau`: `u_1 = -y_1' - 5 y_1 + 8 int_t^inf
/// e^{t - tau} y_1`.
#[test]
fn the_two_by_two_inverse_is_the_partial_fractions_of_g_inverse() {
    let plant = MimoPlant::continuous(two_by_two()).unwrap();
    assert_eq!(plant.relative_degrees(), &[1, 1]);
    let zeros = plant.zeros().unwrap();
    assert_eq!(zeros.len(), 1);
    assert!((zeros[0].re - 1.0).abs() < 1e-12 && zeros[0].im == 0.0);
    let refs = vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.0, 2.0, 0.0, 0.0).unwrap(),
    ];
    let inverse = plant.invert(refs, &InversionOptions::default()).unwrap();
    let p = septic_coefficients(1.0, 1.0, 1.0);
    let dp = derivative(&p);
    let y1 = |t: f64| {
        if t <= 1.0 {
            0.0
        } else if t >= 2.0 {
            1.0
        } else {
            eval(&p, t)
        }
    };
    let dy1 = |t: f64| {
        if t <= 1.0 || t >= 2.0 {
            0.0
        } else {
            eval(&dp, t)
        }
    };
    let truth = |t: f64| -dy1(t) - 5.0 * y1(t) + 8.0 * anticausal(t, &p, 1.0, 2.0);
    let s = inverse.sample_range(1e-3, [-2.0, 6.0]).unwrap();
    let peak = (0..s.len())
        .map(|k| truth(s.t[k]).abs())
        .fold(0.0, f64::max);
    assert!(peak > 3.0);
    let mut worst: f64 = 0.0;
    for k in 0..s.len() {
        let want = truth(s.t[k]);
        worst = worst
            .max((s.u[(k, 0)] - want).abs())
            .max((s.u[(k, 1)] + want).abs());
    }
    eprintln!("2x2 against the partial fractions: max error {worst:e}, peak {peak}");
    assert!(
        worst < 1e-8 * peak,
        "max error {worst:e} against a peak of {peak}"
    );
    // The final input G(0)^{-1} (1, 0) = (3, -3); G(0) = [[1, 2/3], [1, 1]] by hand.
    let g0 = plant.dc_gain().unwrap();
    for (got, want) in g0.iter().zip([1.0, 1.0, 2.0 / 3.0, 1.0]) {
        assert!((got - want).abs() < 1e-14, "G(0) entry {got} vs {want}");
    }
    let end = inverse.sample_at(&[30.0]).unwrap();
    assert!((end.u[(0, 0)] - 3.0).abs() < 1e-12 && (end.u[(0, 1)] + 3.0).abs() < 1e-12);
    // The state reproduces both outputs: y = C x_d.
    let c = plant.state_space().c();
    for k in (0..s.len()).step_by(97) {
        let x = s.x.row(k).transpose();
        let y = c * x;
        assert!((y[0] - s.y[(k, 0)]).abs() < 1e-12 && y[1].abs() < 1e-12);
    }
}

/// The largest output error of the plant `ss` fed the inverse `s` (sampled every `h / 2`) by a
/// fixed-step RK4 of its own, from the inverse's first state (the input at the step's midpoint
/// is the sample between), against the references.
fn replay_error<R: stinv::reference::Reference>(
    ss: &MimoStateSpace,
    s: &stinv::plants::linear::mimo::MimoSamples,
    refs: &[R],
) -> f64 {
    use nalgebra::DVector;
    let h = 2.0 * (s.t[1] - s.t[0]);
    let m = ss.m();
    let u_at = |k: usize| DVector::from_fn(m, |j, _| s.u[(k, j)]);
    let f = |x: &DVector<f64>, u: &DVector<f64>| ss.a() * x + ss.b() * u;
    let mut x = s.x.row(0).transpose();
    let mut worst: f64 = 0.0;
    let mut k = 0;
    while k + 2 < s.len() {
        let (u0, um, u1) = (u_at(k), u_at(k + 1), u_at(k + 2));
        let k1 = f(&x, &u0);
        let k2 = f(&(&x + &k1 * (h / 2.0)), &um);
        let k3 = f(&(&x + &k2 * (h / 2.0)), &um);
        let k4 = f(&(&x + &k3 * h), &u1);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        k += 2;
        let y = ss.c() * &x + ss.d() * u_at(k);
        for (i, r) in refs.iter().enumerate() {
            worst = worst.max((y[i] - r.y(s.t[k])).abs());
        }
    }
    worst
}

/// Fed to the plant, the inverse makes it follow references moving on different windows.
#[test]
fn the_plant_fed_the_inverse_follows_references_moving_on_different_windows() {
    let ss = two_by_two();
    let plant = MimoPlant::continuous(ss.clone()).unwrap();
    // y_1 moves by 1 over [1, 2], y_2 by -0.5 over [2.5, 4]: the window covers both.
    let refs = vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(2.5, 4.0, 0.0, -0.5).unwrap(),
    ];
    let inverse = plant
        .invert(refs.clone(), &InversionOptions::default())
        .unwrap();
    assert_eq!(inverse.transition(), (1.0, 4.0));
    let [a, b] = inverse.window();
    assert!(a < -10.0 && b > 4.0, "window {a} .. {b}");
    let s = inverse.sample_range(5e-5, [-2.0, 6.0]).unwrap();
    let worst = replay_error(&ss, &s, &refs);
    assert!(worst < 1e-9, "tracking error {worst:e}");
}

/// Relative degrees `(0, 1)` (a feedthrough on the first output) and `(1, 1)` without any
/// zero: `y_1 = x_1 + u_1`, `y_2 = x_2`, `x' = diag(-1, -2) x + u`. By hand the second input is
/// `u_2 = y_2' + 2 y_2` and the zero dynamics `x_1' = -2 x_1 + y_1` (a zero at -2); without
/// the feedthrough both inputs are `u_i = y_i' + a_i y_i`.
#[test]
fn feedthrough_and_no_zeros_are_inverted_exactly() {
    let refs = vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.2, 1.8, 0.0, -2.0).unwrap(),
    ];
    use stinv::reference::Reference;
    for d11 in [1.0, 0.0] {
        let ss = MimoStateSpace::from_rows(
            &[vec![-1.0, 0.0], vec![0.0, -2.0]],
            &[vec![1.0, 0.0], vec![0.0, 1.0]],
            &[vec![1.0, 0.0], vec![0.0, 1.0]],
            &[vec![d11, 0.0], vec![0.0, 0.0]],
        )
        .unwrap();
        let plant = MimoPlant::continuous(ss.clone()).unwrap();
        let zeros = plant.zeros().unwrap();
        if d11 == 1.0 {
            assert_eq!(plant.relative_degrees(), &[0, 1]);
            assert!(
                zeros.len() == 1 && (zeros[0].re + 2.0).abs() < 1e-13,
                "{zeros:?}"
            );
        } else {
            assert_eq!(plant.relative_degrees(), &[1, 1]);
            assert!(zeros.is_empty());
        }
        let inverse = plant
            .invert(refs.clone(), &InversionOptions::default())
            .unwrap();
        let s = inverse.sample_range(5e-5, [0.0, 4.0]).unwrap();
        for k in (0..s.len()).step_by(101) {
            let jet = refs[1].jet(s.t[k], 1);
            let want = jet.d(1) + 2.0 * jet.d(0);
            assert!((s.u[(k, 1)] - want).abs() < 1e-12, "u_2 at {}", s.t[k]);
            if d11 == 0.0 {
                let jet = refs[0].jet(s.t[k], 1);
                assert!((s.u[(k, 0)] - jet.d(1) - jet.d(0)).abs() < 1e-12);
            }
        }
        let worst = replay_error(&ss, &s, &refs);
        assert!(worst < 1e-9, "D11 = {d11}: tracking error {worst:e}");
    }
}

#[test]
fn bad_plants_and_references_are_refused_by_value() {
    // Two inputs, one output.
    let err = MimoStateSpace::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, -2.0]],
        &[vec![1.0, 0.0], vec![0.0, 1.0]],
        &[vec![1.0, 1.0]],
        &[],
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            LinearError::NotSquare {
                inputs: 2,
                outputs: 1
            }
        ),
        "{err}"
    );
    // Both outputs see the same input combination: D* = [[1, 1], [1, 1]] is singular.
    let ss = MimoStateSpace::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, -2.0]],
        &[vec![1.0, 1.0], vec![0.0, 0.0]],
        &[vec![1.0, 0.0], vec![1.0, 0.0]],
        &[],
    )
    .unwrap();
    let err = MimoPlant::continuous(ss).unwrap_err();
    assert!(
        matches!(&err, LinearError::SingularDecoupling { degrees, .. } if degrees == &[1, 1]),
        "{err}"
    );
    assert!(
        err.to_string().contains("no vector relative degree"),
        "{err}"
    );
    // An output that no input reaches.
    let ss = MimoStateSpace::from_rows(
        &[vec![-1.0, 0.0], vec![0.0, -2.0]],
        &[vec![1.0, 0.0], vec![0.0, 0.0]],
        &[vec![1.0, 0.0], vec![0.0, 1.0]],
        &[],
    )
    .unwrap();
    let err = MimoPlant::continuous(ss).unwrap_err();
    assert!(
        matches!(err, LinearError::OutputNotReached { output: 1 }),
        "{err}"
    );
    // A NaN names its entry.
    let err = MimoStateSpace::from_rows(
        &[vec![-1.0]],
        &[vec![1.0, f64::NAN]],
        &[vec![1.0], vec![2.0]],
        &[],
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("B has a non-finite entry (0, 1)"),
        "{err}"
    );
    // One reference for two outputs; a step for an output of relative degree 1.
    let plant = MimoPlant::continuous(two_by_two()).unwrap();
    let one = vec![RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap()];
    let err = plant.invert(one, &InversionOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            LinearError::ReferenceCount {
                given: 1,
                expected: 2
            }
        ),
        "{err}"
    );
}

/// A discrete 2 x 2 plant `G = [[1/(z-0.5), 2/(z+0.4)], [1/(z-0.5), 1/(z-0.5)]]`: by hand
/// `det G = (1.4 - z) / ((z - 0.5)^2 (z + 0.4))`, a transmission zero at `z = 1.4`. Fed its
/// inverse by the plant's own recursion (from the inverse's first state), the outputs are the
/// references at every sample; the input settles to `G(1)^{-1} (1, 0)`.
#[test]
fn a_discrete_plant_fed_its_inverse_is_exact_at_every_sample() {
    let ss = MimoStateSpace::from_rows(
        &[
            vec![0.5, 0.0, 0.0],
            vec![0.0, -0.4, 0.0],
            vec![0.0, 0.0, 0.5],
        ],
        &[vec![1.0, 0.0], vec![0.0, 2.0], vec![0.0, 1.0]],
        &[vec![1.0, 1.0, 0.0], vec![1.0, 0.0, 1.0]],
        &[],
    )
    .unwrap();
    let dt = 0.01;
    let plant = MimoPlant::discrete(ss.clone(), dt).unwrap();
    assert_eq!(plant.relative_degrees(), &[1, 1]);
    let zeros = plant.zeros().unwrap();
    assert!(
        zeros.len() == 1 && (zeros[0].re - 1.4).abs() < 1e-12,
        "{zeros:?}"
    );
    let refs = vec![
        RestToRest::septic(1.0, 2.0, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.5, 2.5, 0.0, 0.3).unwrap(),
    ];
    let inverse = plant
        .invert(refs.clone(), &InversionOptions::default())
        .unwrap();
    let s = inverse.sample(dt).unwrap();
    // The unstable zero's pre-actuation: 1.4^-k falls to 1e-6 in 41 samples.
    assert!(s.t[0] < 1.0 - 40.0 * dt, "window starts at {}", s.t[0]);
    let mut x = s.x.row(0).transpose();
    let mut worst: f64 = 0.0;
    use stinv::reference::Reference;
    for k in 0..s.len() {
        let y = ss.c() * &x;
        let t = s.t[k];
        worst = worst
            .max((y[0] - refs[0].y(t)).abs())
            .max((y[1] - refs[1].y(t)).abs());
        let u = nalgebra::DVector::from_row_slice(&[s.u[(k, 0)], s.u[(k, 1)]]);
        x = ss.a() * &x + ss.b() * u;
    }
    assert!(worst < 1e-12, "tracking error {worst:e}");
    // G(1) = [[2, 2/1.4], [2, 2]] by hand; the last input is G(1)^{-1} (1, 0.3).
    let g1 = plant.dc_gain().unwrap();
    for (got, want) in g1.iter().zip([2.0, 2.0, 2.0 / 1.4, 2.0]) {
        assert!((got - want).abs() < 1e-14, "G(1) entry {got} vs {want}");
    }
    let det = 2.0 * 2.0 - 2.0 / 1.4 * 2.0;
    let want = [
        (2.0 * 1.0 - 2.0 / 1.4 * 0.3) / det,
        (-2.0 * 1.0 + 2.0 * 0.3) / det,
    ];
    let last = s.len() - 1;
    for (j, w) in want.iter().enumerate() {
        assert!(
            (s.u[(last, j)] - w).abs() < 1e-9,
            "u_{j} = {} vs {w}",
            s.u[(last, j)]
        );
    }
}

/// A septic move from `s0` by `h` over `[t0, tf]`, with the hand truths of the 2 x 2 inverse:
/// `y`, `y'` and `I(y) = int_t^inf e^{t - tau} y(tau) d tau`. The polynomial is kept in the
/// local variable `s = (t - t0) / len` (`q(s) = 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7`), so that a
/// short move late in time has no coefficients of `t` that cancel; `p^(k)(t) = q^(k)(s) / len^k`.
struct Septic {
    t0: f64,
    tf: f64,
    s0: f64,
    h: f64,
}

impl Septic {
    const Q: [f64; 8] = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
    fn new(t0: f64, tf: f64, s0: f64, h: f64) -> Self {
        Self { t0, tf, s0, h }
    }
    /// `p^(k)(t)` inside the move.
    fn d(&self, k: usize, t: f64) -> f64 {
        let len = self.tf - self.t0;
        let mut q = Self::Q.to_vec();
        for _ in 0..k {
            q = derivative(&q);
        }
        eval(&q, (t - self.t0) / len) / len.powi(k as i32)
    }
    fn y(&self, t: f64) -> f64 {
        let unit = if t <= self.t0 {
            0.0
        } else if t >= self.tf {
            1.0
        } else {
            self.d(0, t)
        };
        self.s0 + self.h * unit
    }
    fn dy(&self, t: f64) -> f64 {
        if t <= self.t0 || t >= self.tf {
            0.0
        } else {
            self.h * self.d(1, t)
        }
    }
    /// `int_t^inf e^{t - tau} y`: composite Simpson (20,000 panels) of the definition on the
    /// move (its closed form `e^{-tau} (p + .. + p^(7))` cancels terms of `len^-7` for a short
    /// move), `e^{t - max(t, tf)}` after it.
    fn i(&self, t: f64) -> f64 {
        let a = t.max(self.t0);
        let piece = if a < self.tf {
            let n = 20_000;
            let step = (self.tf - a) / n as f64;
            let f = |tau: f64| (t - tau).exp() * self.d(0, tau);
            let mut sum = f(a) + f(self.tf);
            for k in 1..n {
                sum += f(a + k as f64 * step) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            sum * step / 3.0
        } else {
            0.0
        };
        self.s0 + self.h * ((t - t.max(self.tf)).exp() + piece)
    }
    fn reference(&self) -> RestToRest {
        RestToRest::septic(self.t0, self.tf, self.s0, self.h).unwrap()
    }
}

/// `G^{-1}` of the 2 x 2 plant element by element (see the first test):
/// `(s+1)(s+3)/(1-s) y = -(y' + 5 y) + 8 I(y)` and `(s+1)^2/(1-s) y = -(y' + 3 y) + 4 I(y)`.
fn truth_2x2(t: f64, y1: &Septic, y2: &Septic) -> [f64; 2] {
    let p13 = |y: &Septic| -(y.dy(t) + 5.0 * y.y(t)) + 8.0 * y.i(t);
    let p11 = |y: &Septic| -(y.dy(t) + 3.0 * y.y(t)) + 4.0 * y.i(t);
    [p13(y1) - 2.0 * p11(y2), -p13(y1) + p13(y2)]
}

/// A long move of `y_1` (from 0.5, over 10 s) and a short one of `y_2` (0.1 s, inside it),
/// evaluated at a few times only: the short transition is resolved by steps of its own (not
/// one quadrature step of the long one), and the rest values before the moves are not zero.
#[test]
fn references_on_very_different_windows_are_exact_at_a_few_times() {
    let plant = MimoPlant::continuous(two_by_two()).unwrap();
    let (y1, y2) = (
        Septic::new(0.0, 10.0, 0.5, 1.0),
        Septic::new(3.0, 3.1, -0.2, 0.2),
    );
    let inverse = plant
        .invert(
            vec![y1.reference(), y2.reference()],
            &InversionOptions::default(),
        )
        .unwrap();
    let times = [-3.0, 2.0, 3.0, 3.04, 3.1, 5.0, 9.99, 12.0];
    let s = inverse.sample_at(&times).unwrap();
    let peak = (0..2000)
        .map(|k| {
            let u = truth_2x2(-2.0 + 0.007 * k as f64, &y1, &y2);
            u[0].abs().max(u[1].abs())
        })
        .fold(0.0, f64::max);
    for (k, &t) in times.iter().enumerate() {
        let want = truth_2x2(t, &y1, &y2);
        for (j, w) in want.iter().enumerate() {
            let err = (s.u[(k, j)] - w).abs();
            assert!(
                err < 1e-8 * peak,
                "u_{j}({t}) = {} vs {w} (peak {peak})",
                s.u[(k, j)]
            );
        }
    }
}

/// Relative degrees (2, 2) in discrete time without unstable zeros: the inputs move two
/// samples before the outputs, and the default window holds them, so the plant fed the inverse
/// from rest follows both references.
#[test]
fn a_discrete_plant_of_delay_two_is_tracked_from_rest() {
    let ss = MimoStateSpace::from_rows(
        &[
            vec![0.5, 1.0, 0.0, 0.0],
            vec![0.0, 0.3, 0.0, 0.0],
            vec![0.0, 0.0, 0.5, 1.0],
            vec![0.0, 0.2, 0.0, 0.3],
        ],
        &[
            vec![0.0, 0.0],
            vec![1.0, 0.0],
            vec![0.0, 0.0],
            vec![0.5, 1.0],
        ],
        &[vec![1.0, 0.0, 0.0, 0.0], vec![0.0, 0.0, 1.0, 0.0]],
        &[],
    )
    .unwrap();
    let dt = 0.01;
    let plant = MimoPlant::discrete(ss.clone(), dt).unwrap();
    assert_eq!(plant.relative_degrees(), &[2, 2]);
    let refs = vec![
        RestToRest::septic(1.0, 1.5, 0.0, 1.0).unwrap(),
        RestToRest::septic(1.2, 1.4, 0.0, -0.5).unwrap(),
    ];
    let inverse = plant
        .invert(refs.clone(), &InversionOptions::default())
        .unwrap();
    let s = inverse.sample(dt).unwrap();
    use stinv::reference::Reference;
    let mut x = nalgebra::DVector::zeros(4);
    let mut worst: f64 = 0.0;
    for k in 0..s.len() {
        let y = ss.c() * &x;
        for (i, r) in refs.iter().enumerate() {
            worst = worst.max((y[i] - r.y(s.t[k])).abs());
        }
        let u = nalgebra::DVector::from_row_slice(&[s.u[(k, 0)], s.u[(k, 1)]]);
        x = ss.a() * &x + ss.b() * u;
    }
    assert!(worst < 1e-12, "tracking error from rest {worst:e}");
    assert!(s.u.row(0).amax() == 0.0, "the first input is at rest");
}
