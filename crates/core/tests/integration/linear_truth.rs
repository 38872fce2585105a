//! Linear plants against truths that share no code with the solver: the partial fractions of
//! `G^{-1}` (a polynomial part on the derivatives of `y_d` plus one causal or anti-causal
//! first-order filter per zero, integrated in closed form on the piecewise-polynomial
//! reference), and, in discrete time, the transfer function's difference equation.

use stinv::inversion::{invert, InversionOptions, Method, NoObserver};
use stinv::plants::linear::{Baseline, DiscreteOptions, DiscretePlant, LinearPlant};
use stinv::reference::{RestToRest, Trajectory};
use stinv::system::NormalForm;

// ---- polynomials, lowest power first (the test's own, independent of the crate's) ----

fn deriv(p: &[f64]) -> Vec<f64> {
    p.iter()
        .enumerate()
        .skip(1)
        .map(|(k, c)| k as f64 * c)
        .collect()
}

fn eval(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, c| acc * x + c)
}

fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// `prod (s - r_i)`, lowest power first.
fn from_roots(roots: &[f64]) -> Vec<f64> {
    roots.iter().fold(vec![1.0], |p, r| mul(&p, &[-r, 1.0]))
}

/// Quotient of `num / den` (both lowest first, `den` monic).
fn quotient(num: &[f64], den: &[f64]) -> Vec<f64> {
    let mut rem = num.to_vec();
    let dd = den.len() - 1;
    if num.len() <= dd {
        return vec![0.0];
    }
    let mut q = vec![0.0; num.len() - dd];
    for k in (0..q.len()).rev() {
        let c = rem[k + dd] / den[dd];
        q[k] = c;
        for (j, dj) in den.iter().enumerate() {
            rem[k + j] -= c * dj;
        }
    }
    q
}

/// The septic rest-to-rest move of `height` from 0 over `[t0, t0 + 1]`, in powers of `t`.
fn septic_in_t(t0: f64, height: f64) -> Vec<f64> {
    // 35 s^4 - 84 s^5 + 70 s^6 - 20 s^7 with s = t - t0.
    let s = [-t0, 1.0];
    let mut out = vec![0.0];
    let mut pow = vec![1.0];
    for k in 0..=7 {
        let c = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0][k] * height;
        let term: Vec<f64> = pow.iter().map(|v| v * c).collect();
        if term.len() > out.len() {
            out.resize(term.len(), 0.0);
        }
        for (i, v) in term.iter().enumerate() {
            out[i] += v;
        }
        pow = mul(&pow, &s);
    }
    out
}

/// The nodes and weights of `n`-point Gauss-Legendre quadrature on `[-1, 1]` (Newton on the
/// Legendre polynomial from the Chebyshev guesses).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                // P_n(x) and P_n'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// A piecewise-polynomial reference: 0 before `t0`, `p` on `[t0, t1]`, `h` after.
struct Piecewise {
    t0: f64,
    t1: f64,
    p: Vec<f64>,
    h: f64,
}

impl Piecewise {
    fn pieces(&self) -> [(f64, f64, Vec<f64>); 3] {
        [
            (f64::NEG_INFINITY, self.t0, vec![0.0]),
            (self.t0, self.t1, self.p.clone()),
            (self.t1, f64::INFINITY, vec![self.h]),
        ]
    }

    fn derivative(&self, t: f64, k: usize) -> f64 {
        for (lo, hi, p) in self.pieces() {
            if t >= lo && t < hi {
                let mut q = p;
                for _ in 0..k {
                    q = deriv(&q);
                    if q.is_empty() {
                        return 0.0;
                    }
                }
                return eval(&q, t);
            }
        }
        0.0
    }

    /// `S_a(x) = sum_k p^(k)(x) / a^(k+1)`: `int e^{-a tau} p = -e^{-a tau} S_a`.
    fn s_a(p: &[f64], a: f64, x: f64) -> f64 {
        let mut q = p.to_vec();
        let mut out = 0.0;
        let mut apow = a;
        while !q.is_empty() {
            out += eval(&q, x) / apow;
            q = deriv(&q);
            apow *= a;
        }
        out
    }

    /// The bounded solution of `v' = a v + y` at `t`: causal for `a < 0`
    /// (`int_{-inf}^t e^{a(t - tau)} y`), anti-causal for `a > 0` (`-int_t^inf`).
    fn filter(&self, a: f64, t: f64) -> f64 {
        // int_alpha^beta e^{a (t - tau)} p = e^{a (t - alpha)} S(alpha) - e^{a (t - beta)} S(beta)
        // in closed form; on a finite piece with a slow mode (|a| < 1, where S's terms
        // p^(k) / a^(k+1) cancel) by 40-point Gauss-Legendre quadrature instead, exact to
        // round-off for a polynomial of degree 7 times an exponential of rate below 1.
        let part = |alpha: f64, beta: f64, p: &[f64]| {
            if alpha.is_finite() && beta.is_finite() && a.abs() < 1.0 {
                let (mid, half) = (0.5 * (alpha + beta), 0.5 * (beta - alpha));
                return gauss_legendre(40)
                    .iter()
                    .map(|(x, w)| {
                        let tau = mid + half * x;
                        w * half * (a * (t - tau)).exp() * eval(p, tau)
                    })
                    .sum();
            }
            let term = |x: f64| {
                if x.is_infinite() {
                    0.0
                } else {
                    (a * (t - x)).exp() * Self::s_a(p, a, x)
                }
            };
            term(alpha) - term(beta)
        };
        let mut v = 0.0;
        for (lo, hi, p) in self.pieces() {
            if a < 0.0 {
                let hi = hi.min(t);
                if lo < hi {
                    v += part(lo, hi, &p);
                }
            } else {
                let lo = lo.max(t);
                if lo < hi {
                    v -= part(lo, hi, &p);
                }
            }
        }
        v
    }
}

/// The partial-fraction truth of `u_d = G^{-1} y_d` for `G = k prod(s - z_i) / den(s)` with
/// distinct real zeros `z_i` and `den` lowest power first, monic.
fn truth(k: f64, zeros: &[f64], den: &[f64], y: &Piecewise, t: f64) -> f64 {
    let b = from_roots(zeros);
    let q = quotient(den, &b);
    let mut u = 0.0;
    for (j, c) in q.iter().enumerate() {
        u += c * y.derivative(t, j);
    }
    for (i, &z) in zeros.iter().enumerate() {
        let others: f64 = zeros
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, w)| z - w)
            .product();
        let residue = eval(den, z) / others;
        u += residue * y.filter(z, t);
    }
    u / k
}

/// Highest-power-first coefficients for the crate.
fn hi_first(p: &[f64]) -> Vec<f64> {
    p.iter().rev().copied().collect()
}

fn septic_reference() -> (Trajectory, Piecewise) {
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let y = Piecewise {
        t0: 1.0,
        t1: 2.0,
        p: septic_in_t(1.0, 1.0),
        h: 1.0,
    };
    (traj, y)
}

#[test]
fn the_issue_example_matches_partial_fractions_to_1e_8() {
    // G(s) = (1 - s) / ((s + 1)(s + 2)(s + 3)) = -(s - 1) / den.
    let den = from_roots(&[-1.0, -2.0, -3.0]);
    let plant = LinearPlant::from_tf(&[-1.0, 1.0], &hi_first(&den)).unwrap();
    assert_eq!(plant.relative_degree(), 2);
    let (traj, y) = septic_reference();
    // Both exact solvers: the sweeps and the Chebyshev collocation.
    for method in [Method::Exact, Method::Spectral] {
        let inv = invert(
            &plant,
            &traj,
            &InversionOptions::with_method(method),
            &mut NoObserver,
        )
        .unwrap();
        assert_eq!(inv.window(), [0.99, 2.01]); // the transition (1 % margins): exact tails outside
        let mut peak = 0.0f64;
        let mut worst = 0.0f64;
        for i in 0..=1300 {
            let t = -5.0 + i as f64 * 0.01;
            let want = truth(-1.0, &[1.0], &den, &y, t);
            let got = inv.eval(t).unwrap().u;
            peak = peak.max(want.abs());
            worst = worst.max((got - want).abs());
        }
        eprintln!("issue example, {method}: max |u_d - truth| = {worst:e}, peak {peak}");
        assert!(
            worst < 1e-8,
            "{method}: max |u_d - truth| = {worst:e} (peak {peak})"
        );
        // Final value 1/G(0) = 6, pre-actuation ~ e^t.
        assert!((inv.eval(8.0).unwrap().u - 6.0).abs() < 1e-12);
        let (u_a, u_b) = (inv.eval(-3.0).unwrap().u, inv.eval(-2.0).unwrap().u);
        assert!(
            ((u_b / u_a).ln() - 1.0).abs() < 1e-9,
            "growth rate {}",
            (u_b / u_a).ln()
        );
    }
    assert!((plant.dc_gain().unwrap() - 1.0 / 6.0).abs() < 1e-15);
}

#[test]
fn relative_degrees_0_to_3_match_partial_fractions() {
    let (traj, y) = septic_reference();
    // (gain k, zeros, poles): r = n - m.
    let cases: [(f64, &[f64], &[f64]); 4] = [
        (1.0, &[2.0], &[-3.0]),                               // r = 0: (s - 2)/(s + 3)
        (2.0, &[2.0, -0.5], &[-1.0, -3.0, -4.0]),             // r = 1
        (1.5, &[0.7, -2.5], &[-1.0, -2.0, -3.0, -0.8]),       // r = 2, zeros both sides
        (3.0, &[1.0, -4.0], &[-1.0, -2.0, -3.0, -5.0, -6.0]), // r = 3
    ];
    for (k, zeros, poles) in cases {
        let den = from_roots(poles);
        let num: Vec<f64> = from_roots(zeros).iter().map(|c| c * k).collect();
        let plant = LinearPlant::from_tf(&hi_first(&num), &hi_first(&den)).unwrap();
        assert_eq!(plant.relative_degree(), poles.len() - zeros.len());
        let mut z: Vec<f64> = plant.zeros().unwrap().iter().map(|e| e.re).collect();
        z.sort_by(f64::total_cmp);
        let mut want_z = zeros.to_vec();
        want_z.sort_by(f64::total_cmp);
        for (a, b) in z.iter().zip(&want_z) {
            assert!((a - b).abs() < 1e-9, "zeros {z:?} vs {want_z:?}");
        }
        for method in [Method::Exact, Method::Spectral] {
            let inv = invert(
                &plant,
                &traj,
                &InversionOptions::with_method(method),
                &mut NoObserver,
            )
            .unwrap();
            let mut peak = 0.0f64;
            let mut worst = 0.0f64;
            for i in 0..=1000 {
                let t = -3.0 + i as f64 * 0.01;
                let want = truth(k, zeros, &den, &y, t);
                let got = inv.eval(t).unwrap().u;
                peak = peak.max(want.abs());
                worst = worst.max((got - want).abs());
            }
            eprintln!(
                "r = {}, {method}: max |u_d - truth| = {worst:e}, peak {peak}",
                poles.len() - zeros.len()
            );
            assert!(
                worst < 1e-8 * peak.max(1.0),
                "r = {}, {method}: max |u_d - truth| = {worst:e} (peak {peak})",
                poles.len() - zeros.len()
            );
        }
    }
}

#[test]
fn state_space_and_tf_forms_give_the_same_inverse() {
    // A modal two-mass model written by hand: the same plant as its transfer function.
    // x = (p1, p2, v1, v2); force on mass 1, output: position of mass 2 minus 0.3 x mass 1
    // (non-collocated with a right-half-plane zero).
    let (k, c) = (4.0, 0.2);
    let a = vec![
        vec![0.0, 0.0, 1.0, 0.0],
        vec![0.0, 0.0, 0.0, 1.0],
        vec![-k, k, -c, c],
        vec![k, -k, c, -c - 0.1],
    ];
    let ss = stinv::plants::linear::StateSpace::from_rows(
        &a,
        &[0.0, 0.0, 1.0, 0.0],
        &[-0.3, 1.0, 0.0, 0.0],
        0.0,
    )
    .unwrap();
    let plant = LinearPlant::new(ss).unwrap();
    let zeros = plant.zeros().unwrap();
    assert!(zeros.iter().any(|z| z.re > 0.0), "{zeros:?}");
    let traj = Trajectory::Polynomial(RestToRest::new(1.0, 3.0, 0.0, 0.1, 4).unwrap());
    // The collocation's inverse replays through the plant (the generic check of an inverse:
    // y_d reproduced open loop); the default, the exponential convolution (no replay: it is
    // exact), gives the same u_d.
    let spectral = invert(
        &plant,
        &traj,
        &InversionOptions::with_method(Method::Spectral),
        &mut NoObserver,
    )
    .unwrap();
    assert!(
        spectral.replay_max_error.unwrap() < 1e-9,
        "{:?}",
        spectral.replay_max_error
    );
    let inv = invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
    assert_eq!(inv.method, Method::Modal);
    assert_eq!(inv.replay_max_error, None);
    let mut worst = 0.0f64;
    for i in 0..=400 {
        let t = 0.5 + i as f64 * 0.01;
        worst = worst.max((inv.eval(t).unwrap().u - spectral.eval(t).unwrap().u).abs());
    }
    assert!(worst < 1e-9 * spectral.u_max().unwrap(), "{worst:e}");
}

// ---- discrete time ----

/// `sum_i den_i y[k - i] = sum_i num_i u[k - i]` (highest power first, padded): the residual
/// of the difference equation of `G(z) = num/den` on the given samples.
fn difference_residual(num: &[f64], den: &[f64], y: &[f64], u: &[f64]) -> f64 {
    let n = den.len() - 1;
    let mut numf = vec![0.0; den.len() - num.len()];
    numf.extend_from_slice(num);
    let mut worst = 0.0f64;
    for k in n..y.len() {
        let mut r = 0.0;
        for i in 0..=n {
            r += den[i] * y[k - i] - numf[i] * u[k - i];
        }
        worst = worst.max(r.abs());
    }
    worst
}

#[test]
fn discrete_inverses_satisfy_the_difference_equation_for_delays_1_and_2() {
    // Zeros 1.5 (outside) and 0.4, poles 0.5, 0.6 (+ 0.2 for delay 2).
    let cases: [(&[f64], &[f64]); 2] = [
        (&[1.5, 0.4], &[0.5, 0.6, 0.3]),
        (&[1.5, 0.4], &[0.5, 0.6, 0.3, 0.2]),
    ];
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    for (zeros, poles) in cases {
        let num = hi_first(&from_roots(zeros));
        let den = hi_first(&from_roots(poles));
        let plant = DiscretePlant::from_tf(&num, &den, 0.01).unwrap();
        assert_eq!(plant.delay(), poles.len() - zeros.len());
        let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
        let [k0, k1] = inv.range();
        let u = inv.inputs(k0, k1).unwrap();
        let yd: Vec<f64> = (k0..=k1).map(|k| inv.y(k)).collect();
        // The difference equation holds between y_d and u_d (no state-space code involved).
        let res = difference_residual(&num, &den, &yd, &u);
        eprintln!("delay {}: residual {res:e}, track {:e}, zpetc {:e}, zmetc {:e}, npz {:e}, causal {:?}/{:e}", plant.delay(), inv.track("s", k0, u.clone()).unwrap().max_error,
            inv.baseline(Baseline::Zpetc, k0, k1).unwrap().max_error, inv.baseline(Baseline::Zmetc, k0, k1).unwrap().max_error, inv.baseline(Baseline::NpzIgnore, k0, k1).unwrap().max_error, inv.baseline(Baseline::Causal, k0, k1).unwrap().diverged_at, inv.baseline(Baseline::Causal, k0, k1).unwrap().u_max);
        assert!(res < 1e-12, "delay {}: residual {res:e}", plant.delay());
        // The plant's response from rest reproduces y_d to round-off.
        let run = inv.track("stable-inversion", k0, u.clone()).unwrap();
        assert!(
            run.max_error < 1e-11,
            "delay {}: {:e}",
            plant.delay(),
            run.max_error
        );
        // The pre-actuation decays like 1.5^k backwards; the final value is 1/G(1).
        let g1 = plant.dc_gain().unwrap();
        assert!((u.last().unwrap() - 1.0 / g1).abs() < 1e-10);
        let (a, b) = (inv.at(k0 + 10).u, inv.at(k0 + 11).u);
        assert!((b / a - 1.5).abs() < 1e-6, "ratio {}", b / a);
        // Single samples agree with the fast sequence and the bulk samples (tails included).
        assert!((inv.at(k0 + 77).u - u[77]).abs() < 1e-13);
        let bulk = inv.sample(k0 - 5, k1 + 5).unwrap();
        let n = plant.state_space().n();
        for (i, k) in [
            (0usize, k0 - 5),
            (5, k0),
            (100, k0 + 95),
            (bulk.k.len() - 1, k1 + 5),
        ] {
            let p = inv.at(k);
            assert_eq!(bulk.k[i], k);
            assert!((bulk.u[i] - p.u).abs() < 1e-13);
            for j in 0..n {
                assert!((bulk.x[i * n + j] - p.x[j]).abs() < 1e-12, "x at k = {k}");
            }
        }
        // Baselines: ZPETC and ZMETC track approximately, the causal inverse diverges.
        let zp = inv.baseline(Baseline::Zpetc, k0, k1).unwrap();
        let zm = inv.baseline(Baseline::Zmetc, k0, k1).unwrap();
        let npz = inv.baseline(Baseline::NpzIgnore, k0, k1).unwrap();
        let causal = inv.baseline(Baseline::Causal, k0, k1).unwrap();
        for b in [&zp, &zm, &npz] {
            assert!(b.diverged_at.is_none(), "{}", b.name);
            assert!(
                b.max_error > 1e3 * run.max_error.max(1e-15),
                "{}: {}",
                b.name,
                b.max_error
            );
            assert!(b.max_error < 0.2, "{}: {}", b.name, b.max_error);
        }
        assert!(
            causal.diverged_at.is_some() || causal.u_max > 1e6,
            "{causal:?}"
        );
    }
}

#[test]
fn zero_on_the_unit_circle_is_refused() {
    let plant = DiscretePlant::from_tf(&[1.0, -1.0], &[1.0, -0.5, 0.06], 0.1).unwrap();
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let e = plant
        .invert(&traj, &DiscreteOptions::default())
        .unwrap_err();
    assert!(e.to_string().contains("unit circle"), "{e}");
}

// ---- property tests ----

mod properties {
    use super::*;
    use proptest::prelude::*;

    /// The largest `|u(t) - truth|` and `|truth|` on `[-4, 8]` s (step 0.1 s).
    fn against_truth(
        u: impl Fn(f64) -> f64,
        gain: f64,
        zeros: &[f64],
        den: &[f64],
        y: &Piecewise,
    ) -> (f64, f64) {
        let (mut worst, mut peak) = (0.0f64, 0.0f64);
        for i in 0..=120 {
            let t = -4.0 + i as f64 * 0.1;
            let want = truth(gain, zeros, den, y, t);
            peak = peak.max(want.abs());
            worst = worst.max((u(t) - want).abs());
        }
        (worst, peak)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// Random plants with known distinct real zeros on both sides and stable real poles:
        /// the inverse matches the partial-fraction truth.
        #[test]
        fn random_linear_plants_match_partial_fractions(
            zeros in proptest::collection::vec(prop_oneof![-3.0..-0.3f64, 0.3..3.0f64], 1..3),
            extra_poles in proptest::collection::vec(-4.0..-0.5f64, 1..3),
            gain in prop_oneof![-3.0..-0.2f64, 0.2..3.0f64],
        ) {
            // Distinct zeros (at least 0.2 apart); poles = one per zero plus the extra ones.
            let mut zs = zeros.clone();
            zs.sort_by(f64::total_cmp);
            prop_assume!(zs.windows(2).all(|w| w[1] - w[0] > 0.2));
            let mut poles: Vec<f64> = zs.iter().enumerate().map(|(i, _)| -0.7 - 0.9 * i as f64).collect();
            poles.extend(extra_poles.iter());
            let den = from_roots(&poles);
            let num: Vec<f64> = from_roots(&zs).iter().map(|c| c * gain).collect();
            let plant = LinearPlant::from_tf(&hi_first(&num), &hi_first(&den)).unwrap();
            prop_assert_eq!(plant.relative_degree(), poles.len() - zs.len());
            let (traj, y) = septic_reference();
            let inv = invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
            let (worst, peak) = against_truth(|t| inv.eval(t).unwrap().u, gain, &zs, &den, &y);
            prop_assert!(worst < 1e-7 * peak.max(1.0), "max |u_d - truth| = {:e}, peak {}", worst, peak);
        }

        /// Issue 22's property: random plants as motion engineers have them, with up to two
        /// integrators (a rigid body), a lightly damped resonance (`zeta` 0.005 to 0.05), real
        /// zeros on both sides and a gain anywhere in `1e+-12`: the inverse matches the
        /// partial-fraction truth to 1e-8 of its peak, and rests at `y_end / G(0)` (0 with an
        /// integrator) long after the move.
        #[test]
        fn random_rigid_resonant_plants_match_partial_fractions(
            zeros in proptest::collection::vec(prop_oneof![-3.0..-0.3f64, 0.3..3.0f64], 1..3),
            integrators in 0usize..3,
            omega in 0.5..20.0f64,
            zeta in 0.005..0.05f64,
            decade in -12.0..12.0f64,
            negative in proptest::bool::ANY,
        ) {
            let mut zs = zeros.clone();
            zs.sort_by(f64::total_cmp);
            prop_assume!(zs.windows(2).all(|w| w[1] - w[0] > 0.2));
            let gain = if negative { -1.0 } else { 1.0 } * 10f64.powf(decade);
            // den = s^integrators (s^2 + 2 zeta omega s + omega^2) prod (s + 0.7 + 0.9 i),
            // lowest power first, monic: relative degree at least 1.
            let mut den = vec![omega * omega, 2.0 * zeta * omega, 1.0];
            for _ in 0..integrators {
                den.insert(0, 0.0);
            }
            let real: Vec<f64> = (0..zs.len().saturating_sub(1)).map(|i| -0.7 - 0.9 * i as f64).collect();
            let den = stinv::plants::linear::poly::mul(&den, &from_roots(&real));
            let num: Vec<f64> = from_roots(&zs).iter().map(|c| c * gain).collect();
            let plant = LinearPlant::from_tf(&hi_first(&num), &hi_first(&den)).unwrap();
            prop_assert_eq!(plant.relative_degree(), den.len() - num.len());
            let (traj, y) = septic_reference();
            let inv = invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
            let (worst, peak) = against_truth(|t| inv.eval(t).unwrap().u, gain, &zs, &den, &y);
            prop_assert!(worst < 1e-8 * peak, "max |u_d - truth| = {:e}, peak {:e}", worst, peak);
            // Rest: u = den(0) / num(0) after the move (y_end = 1).
            let rest = den[0] / num[0];
            let late = inv.eval(1e4).unwrap().u;
            prop_assert!((late - rest).abs() <= 1e-12 * peak, "rest {:e} vs {:e}", late, rest);
            if integrators > 0 {
                prop_assert_eq!(late, 0.0);
            }
        }

        /// The same in discrete time: up to two poles at `z = 1`, a lightly damped pair, real
        /// zeros inside and outside the circle and a gain in `1e+-12`; the inverse reproduces
        /// `y_d` through the plant to 1e-8 of the move (issue 22's discrete bound) and rests
        /// at `den(1) / num(1)` (0 with a pole at 1, to the rounding of the stored
        /// coefficients).
        #[test]
        fn random_rigid_resonant_discrete_plants_track_and_rest(
            zeros in proptest::collection::vec(prop_oneof![-2.5..-1.2f64, -0.8..0.8f64, 1.2..2.5f64], 1..3),
            integrators in 0usize..3,
            angle in 0.05..1.0f64,
            radius in 0.95..0.995f64,
            decade in -12.0..12.0f64,
        ) {
            let mut zs = zeros.clone();
            zs.sort_by(f64::total_cmp);
            prop_assume!(zs.windows(2).all(|w| w[1] - w[0] > 0.1));
            let gain = 10f64.powf(decade);
            // den = (z - 1)^integrators (z^2 - 2 radius cos(angle) z + radius^2) (z - 0.3)^j.
            let mut den_roots_real: Vec<f64> = vec![1.0; integrators];
            den_roots_real.extend(std::iter::repeat_n(0.3, zs.len()));
            let real = from_roots(&den_roots_real);
            let pair = [radius * radius, -2.0 * radius * angle.cos(), 1.0];
            let den = stinv::plants::linear::poly::mul(&real, &pair);
            let num: Vec<f64> = from_roots(&zs).iter().map(|c| c * gain).collect();
            let plant = match DiscretePlant::from_tf(&hi_first(&num), &hi_first(&den), 0.01) {
                Ok(p) => p,
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
            let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
            let [k0, k1] = inv.range();
            let u = inv.inputs(k0, k1).unwrap();
            let run = inv.track("stable-inversion", k0, u).unwrap();
            // (A double pole at 1 beside a pair at radius 0.95 and angle 0.05 is a cluster of
            // four poles near 1, which the stored coefficients place to sqrt(eps) only: there
            // the plant's own response from rest carries some 1e-10 of the move.)
            prop_assert!(run.max_error < 1e-8, "{:e} (u_max {:e})", run.max_error, run.u_max);
            // Rest: den(1) / num(1); for a pole at 1 that is the rounding of den's coefficients
            // summing to 0 (the model as stored integrates to rounding): a rest input of that
            // rounding's size, never an offset of the input's own rounding (about 1e-7 of it
            // before the discrete form was anchored at rest).
            let late = inv.inputs(1_000_000, 1_000_000).unwrap()[0];
            let rest = den.iter().sum::<f64>() / num.iter().sum::<f64>();
            if integrators > 0 {
                prop_assert!(late.abs() <= 1e-9 * run.u_max, "rest {:e} (u_max {:e})", late, run.u_max);
            } else {
                prop_assert!((late - rest).abs() <= 1e-10 * rest.abs().max(run.u_max), "rest {:e} vs {:e}", late, rest);
            }
        }

        /// Random discrete plants: the inverse reproduces y_d through the plant to round-off.
        #[test]
        fn random_discrete_plants_track_to_round_off(
            zeros in proptest::collection::vec(prop_oneof![-2.5..-1.2f64, -0.8..0.8f64, 1.2..2.5f64], 1..3),
            poles in proptest::collection::vec(-0.9..0.9f64, 2..4),
        ) {
            prop_assume!(poles.len() > zeros.len());
            let mut zs = zeros.clone();
            zs.sort_by(f64::total_cmp);
            prop_assume!(zs.windows(2).all(|w| w[1] - w[0] > 0.1));
            prop_assume!(zs.iter().all(|z| (z - 1.0).abs() > 0.05));
            let num = hi_first(&from_roots(&zs));
            let den = hi_first(&from_roots(&poles));
            let plant = match DiscretePlant::from_tf(&num, &den, 0.01) {
                Ok(p) => p,
                Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
            };
            let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
            let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
            let [k0, k1] = inv.range();
            let u = inv.inputs(k0, k1).unwrap();
            let run = inv.track("stable-inversion", k0, u).unwrap();
            let scale = run.u_max.max(1.0);
            prop_assert!(run.max_error < 1e-10 * scale, "{:e} (u_max {})", run.max_error, run.u_max);
        }
    }
}

#[test]
fn plants_without_zeros_invert_as_derivatives_of_y() {
    // G = 1/((s+1)(s+2)): u = y'' + 3 y' + 2 y exactly; n = 1: G = 3/(s+3): u = (y' + 3 y)/3.
    let (traj, y) = septic_reference();
    let g2 = LinearPlant::from_tf(&[1.0], &[1.0, 3.0, 2.0]).unwrap();
    let inv = invert(&g2, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
    let g1 = LinearPlant::from_tf(&[3.0], &[1.0, 3.0]).unwrap();
    let inv1 = invert(&g1, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
    for i in 0..=60 {
        let t = -1.0 + 0.07 * i as f64;
        let want = y.derivative(t, 2) + 3.0 * y.derivative(t, 1) + 2.0 * y.derivative(t, 0);
        // (The truth's septic is expanded in powers of t: it carries some 1e-12 of round-off.)
        let got = inv.eval(t).unwrap().u;
        assert!((got - want).abs() < 1e-10, "t = {t}: {got} vs {want}");
        let want1 = (y.derivative(t, 1) + 3.0 * y.derivative(t, 0)) / 3.0;
        assert!((inv1.eval(t).unwrap().u - want1).abs() < 1e-10, "t = {t}");
    }
    // Discrete without zeros, delay 2: u[k] = (y[k+2] - 0.9 y[k+1] + 0.2 y[k]) / 1.
    let d = DiscretePlant::from_tf(&[1.0], &[1.0, -0.9, 0.2], 0.05).unwrap();
    let dinv = d.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [k0, k1] = dinv.range();
    let u = dinv.inputs(k0, k1).unwrap();
    for (i, uk) in u.iter().enumerate() {
        let k = k0 + i as i64;
        let want = dinv.y(k + 2) - 0.9 * dinv.y(k + 1) + 0.2 * dinv.y(k);
        assert!((uk - want).abs() < 1e-13);
    }
}

#[test]
fn relative_degree_is_read_off_scaled_markov_parameters() {
    // 1/(s + 50)^3: companion entries up to 1.25e5, C A^2 B = 1.
    for a in [30.0, 50.0, 100.0, 1000.0] {
        let den = from_roots(&[-a, -a, -a]);
        let p = LinearPlant::from_tf(&[1.0], &hi_first(&den)).unwrap();
        assert_eq!(p.relative_degree(), 3, "a = {a}");
    }
    // A round-off feedthrough is no feedthrough.
    let ss =
        stinv::plants::linear::StateSpace::from_rows(&[vec![-1.0]], &[1.0], &[1.0], 1e-20).unwrap();
    assert_eq!(ss.relative_degree().unwrap(), 1);
}

#[test]
fn discrete_samples_far_away_and_extreme_indices() {
    let plant =
        DiscretePlant::from_tf(&[1.0, -1.5, 0.44], &[1.0, -1.4, 0.63, -0.09], 0.02).unwrap();
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let g1 = plant.dc_gain().unwrap();
    // The rests, at any distance (powers by squaring; no overflow at the i64 ends).
    assert!((inv.at(i64::MAX).u - 1.0 / g1).abs() < 1e-12);
    assert!(inv.at(i64::MIN).u.abs() < 1e-12);
    assert!((inv.at(10_000_000_000).u - 1.0 / g1).abs() < 1e-12);
    // Ranges that overflow are refused, not looped over.
    assert!(inv.inputs(i64::MIN / 2, i64::MAX / 2 + 10).is_err());
    assert!(inv.sample(i64::MIN, i64::MAX).is_err());
    // A zero near the circle and a fast one: tails stay accurate (computed backward).
    let plant = DiscretePlant::from_tf(
        &hi_first(&from_roots(&[1.01, 10.0])),
        &hi_first(&from_roots(&[0.5, 0.3, 0.2])),
        0.01,
    )
    .unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [k0, k1] = inv.range();
    let u = inv.inputs(k0, k1).unwrap();
    let run = inv.track("stable-inversion", k0, u.clone()).unwrap();
    assert!(run.max_error < 1e-10, "{:e}", run.max_error);
    for k in [k0, k0 + 1000, (k0 + k1) / 2] {
        assert!((inv.at(k).u - u[(k - k0) as usize]).abs() < 1e-12);
    }
}

#[test]
fn samples_before_the_computed_range_of_a_minimum_phase_plant() {
    // No unstable zeros: before ka the inverse rests; every requested sample is there.
    let plant = DiscretePlant::from_tf(&[1.0, -0.5], &hi_first(&from_roots(&[0.2, 0.3, 0.4])), 0.1)
        .unwrap();
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [ka, kb] = inv.computed();
    let u = inv.inputs(ka - 5, kb).unwrap();
    let s = inv.sample(ka - 5, kb).unwrap();
    assert_eq!(u.len(), (kb - ka + 6) as usize);
    assert_eq!(s.k.len(), u.len());
    assert_eq!(s.k[0], ka - 5);
    assert!(u[..5].iter().all(|v| v.abs() < 1e-15));
    // Near the i64 end: no overflow.
    let far = inv.inputs(i64::MAX - 3, i64::MAX - 1).unwrap();
    assert!(far
        .iter()
        .all(|v| (v - 1.0 / plant.dc_gain().unwrap()).abs() < 1e-12));
}

/// A plant with poles at +-5.6e8 (found by the Python property test): a replay would need
/// 2.5e8 restarts of its segments, so it is refused at once, naming the growth rate, instead
/// of integrating for hours; without the replay the inverse itself is fine and bounded.
#[test]
fn a_violently_unstable_plant_is_not_replayed() {
    let den = [6.103515625e-5, 1.0, 0.0, 1.0, -6.405112756218379e16, 0.0];
    let plant = LinearPlant::from_tf(&[-1.0, -1.0], &den).expect("a valid plant");
    let septic = RestToRest::septic(1.0, 2.0, 0.0, 1.0).expect("septic");
    // The replay belongs to the iterative methods (the default, the exponential convolution,
    // is exact and runs none: it inverts this plant as it is, below).
    let opts = InversionOptions {
        tail_tol: 1e-4,
        ..InversionOptions::with_method(Method::Spectral)
    };
    let modal = invert(
        &plant,
        &septic,
        &InversionOptions {
            tail_tol: 1e-4,
            ..InversionOptions::default()
        },
        &mut NoObserver,
    )
    .expect("the exponential convolution needs no replay");
    assert_eq!(modal.replay_max_error, None);
    assert!(modal.points(1e-3).unwrap().iter().all(|p| p.u.is_finite()));
    match invert(&plant, &septic, &opts, &mut NoObserver) {
        Err(stinv::inversion::InversionError::ReplayTooUnstable {
            growth, segments, ..
        }) => {
            assert!((growth / 5.6e8 - 1.0).abs() < 1e-2, "growth {growth:e}");
            assert!(segments > stinv::inversion::MAX_REPLAY_SEGMENTS as f64);
        }
        other => panic!("expected ReplayTooUnstable, got {other:?}"),
    }
    let inv = invert(
        &plant,
        &septic,
        &InversionOptions {
            replay: false,
            ..opts
        },
        &mut NoObserver,
    )
    .expect("the inverse without a replay");
    let points = inv.points(1e-3).expect("samples");
    assert!(points.iter().all(|p| p.u.is_finite()));
}

/// An unstable and stiff plant (poles at +50 and -1e8): its replay is cut into segments, and
/// they share one budget of step attempts, so the explicit replay gives up after
/// `REPLAY_MAX_STEPS` attempts in all (before: that many per segment, for every one of them).
#[test]
fn a_stiff_unstable_plant_spends_one_replay_budget() {
    // (s - 2) / ((s - 50)(s + 1)(1e-8 s + 1))
    let den = mul(&mul(&[1.0, -50.0], &[1.0, 1.0]), &[1e-8, 1.0]);
    let plant = LinearPlant::from_tf(&[1.0, -2.0], &den).expect("a valid plant");
    let septic = RestToRest::septic(1.0, 2.0, 0.0, 1.0).expect("septic");
    // The default (exponential convolution) runs no replay: no false failure.
    let modal = invert(
        &plant,
        &septic,
        &InversionOptions::default(),
        &mut NoObserver,
    )
    .expect("no replay, no failure");
    assert!(modal.converged() && modal.replay_max_error.is_none());
    match invert(
        &plant,
        &septic,
        &InversionOptions::with_method(Method::Spectral),
        &mut NoObserver,
    ) {
        Err(stinv::inversion::InversionError::Replay(
            stinv::integrate::IntegrateError::TooManySteps { max_steps, .. },
        )) => assert_eq!(max_steps, stinv::inversion::REPLAY_MAX_STEPS),
        other => panic!("expected the replay's step budget to run out, got {other:?}"),
    }
}

// ---- issue 27: silent wrong results on linear plants ----

/// A fast zero, `(s -+ 1e4) / ((s + 1)(s + 2)(s + 3))`: `u_d` against the partial fractions
/// (and, at `t = 1.5`, the series `-(1/1e4) sum (D/1e4)^k (D+1)(D+2)(D+3) y` of the issue).
#[test]
fn a_fast_zero_matches_partial_fractions() {
    let den = from_roots(&[-1.0, -2.0, -3.0]);
    let (traj, y) = septic_reference();
    for zero in [1e4, -1e4] {
        let plant = LinearPlant::from_tf(&[1.0, -zero], &hi_first(&den)).unwrap();
        let inv = invert(&plant, &traj, &InversionOptions::default(), &mut NoObserver).unwrap();
        let mut peak = 0.0f64;
        let mut worst = 0.0f64;
        // The truth as `u = (1 / (s - zero)) w` with `w = den(s) y_d` (a continuous piecewise
        // polynomial, y_d being C^3): partial fractions would cancel terms of 1e8 to a result
        // of 1e-3 and carry errors of 1e-8 themselves.
        let mut p = vec![0.0; y.p.len()];
        let mut dk = y.p.clone();
        for c in &den {
            for (pi, di) in p.iter_mut().zip(&dk) {
                *pi += c * di;
            }
            dk = deriv(&dk);
        }
        let w = Piecewise {
            t0: y.t0,
            t1: y.t1,
            p,
            h: den[0] * y.h,
        };
        for i in 0..=1300 {
            let t = -5.0 + i as f64 * 0.01;
            let want = w.filter(zero, t);
            let got = inv.eval(t).unwrap().u;
            peak = peak.max(want.abs());
            worst = worst.max((got - want).abs());
        }
        assert!(
            worst < 1e-8 * peak,
            "zero {zero:e}: max |u_d - truth| = {worst:e} (peak {peak})"
        );
        // The series at t = 1.5 for the zero at +1e4 (the issue's number).
        if zero > 0.0 {
            let u = inv.eval(1.5).unwrap().u;
            assert!((u.abs() - 0.0025468).abs() < 5e-7, "u_d(1.5) = {u}");
        }
        // `auto` solved the linear problem by exponential convolution; the sweeps, asked for
        // explicitly, run at their stability limit there (41 % of the peak off) and say so.
        assert_eq!(inv.method, Method::Modal);
        assert!(inv.note.is_none(), "{:?}", inv.note);
        let sweeps = invert(
            &plant,
            &traj,
            &InversionOptions::with_method(Method::Exact),
            &mut NoObserver,
        )
        .unwrap();
        let note = sweeps.note.clone().unwrap_or_default();
        assert!(note.contains("stiff") && note.contains("1.000e4"), "{note}");
    }
    // Below the stiffness threshold the sweeps are accurate and say nothing: a zero at 30.
    let plant = LinearPlant::from_tf(&[1.0, -30.0], &hi_first(&den)).unwrap();
    let sweeps = invert(
        &plant,
        &traj,
        &InversionOptions::with_method(Method::Exact),
        &mut NoObserver,
    )
    .unwrap();
    assert!(sweeps.note.is_none(), "{:?}", sweeps.note);
}

/// Zeros near the unit circle: the long tail is computed when it fits the cap (1.001 needs
/// about 27,600 samples to 1e-12), and the inverse tracks through the plant from rest; beyond
/// the cap (1.0000001 and a pair at radius 1 + 2e-7) the inverse is refused, naming the zero.
#[test]
fn zeros_near_the_unit_circle_are_computed_or_refused_never_cut() {
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let den = hi_first(&from_roots(&[0.5, 0.3, 0.2]));
    let plant = DiscretePlant::from_tf(&hi_first(&from_roots(&[1.001, 0.4])), &den, 0.01).unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [k0, k1] = inv.range();
    let [ka, _] = inv.computed();
    // ln(1e-12) / ln(1 / 1.001) = 27,645 samples of pre-actuation.
    assert!(ka - k0 >= 27_600, "pre-actuation of {} samples", ka - k0);
    let u = inv.inputs(k0, k1).unwrap();
    let run = inv.track("stable-inversion", k0, u).unwrap();
    assert!(run.max_error < 1e-9, "{:e}", run.max_error);
    // The same plant with a cap below what the tail needs: refused, not cut.
    let opts = DiscreteOptions {
        max_tail_samples: 10_000,
        ..DiscreteOptions::default()
    };
    let e = plant.invert(&traj, &opts).unwrap_err().to_string();
    assert!(
        e.contains("z = 1.001") && e.contains("max_tail_samples = 10000"),
        "{e}"
    );
    // 1 + 1e-7: 2.8e8 samples, beyond any cap.
    let plant =
        DiscretePlant::from_tf(&hi_first(&from_roots(&[1.0000001, 0.4])), &den, 0.01).unwrap();
    let e = plant
        .invert(&traj, &DiscreteOptions::default())
        .unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(
            e,
            stinv::plants::linear::LinearError::TailTooLong { before: true, .. }
        ) && text.contains("z = 1.00000010"),
        "{text}"
    );
    // A pair at radius 1 + 2e-7: (z - r e^{j 0.3})(z - r e^{-j 0.3}).
    let r = 1.0 + 2e-7;
    let pair = [1.0, -2.0 * r * 0.3f64.cos(), r * r];
    let plant = DiscretePlant::from_tf(&pair, &den, 0.01).unwrap();
    let e = plant
        .invert(&traj, &DiscreteOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("|z| - 1 = 2.0") && e.contains("j"), "{e}");
    // The stable side: a zero at 1 - 1e-7 needs 2.8e8 samples of settling.
    let plant =
        DiscretePlant::from_tf(&hi_first(&from_roots(&[1.0 - 1e-7, 0.4])), &den, 0.01).unwrap();
    let e = plant
        .invert(&traj, &DiscreteOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("settling"), "{e}");
}

/// A plant sampled coarsely (dt = 10 s, septic over [100, 300]) from a configuration: the
/// tails are capped in samples, not by max_padding in seconds (which left 10 samples), and
/// the inverse fed through the plant from rest tracks; `[solver] tail_tol` reaches the
/// discrete options.
#[test]
fn a_coarsely_sampled_plant_keeps_its_tails() {
    // Zeros at 1.1 and 0.9: about 290 and 262 samples of tails to 1e-12.
    let toml = "[system]\nkind = \"linear\"\nnum = [1.0, -2.0, 0.99]\nden = [1.0, -0.6, 0.11, -0.006]\ndt = 10.0\n\
                [trajectory]\nkind = \"septic\"\nt0 = 100.0\ntf = 300.0\nheight = 1.0\n\
                [solver]\ntail_tol = 1e-12\n";
    let cfg = stinv::config::Config::from_toml_str(toml).unwrap();
    let sc = stinv::scenario::DiscreteScenario::from_config(&cfg)
        .unwrap()
        .expect("a discrete scenario");
    assert_eq!(sc.options.tail_tol, 1e-12);
    assert!(sc.options.max_tail_samples >= 100_000);
    let report = sc.invert().unwrap();
    let [k0, k1] = report.range;
    // ln(1e-12) / ln(1 / 1.1) = 290 samples before the move (k = 10), 263 after (k = 30).
    assert!(k0 <= 10 - 290 && k1 >= 30 + 262, "range {k0} .. {k1}");
    let run = &report.results[0];
    assert_eq!(run.name, "stable-inversion");
    assert!(run.max_error < 1e-10, "{:e}", run.max_error);
    assert!(run.note.is_none());
}

/// Fed open loop from rest through a plant with a pole outside the unit circle, every result
/// carries a note that says the plant is unstable (the errors measure the growth).
#[test]
fn an_unstable_plant_is_flagged_in_the_comparison() {
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let plant = DiscretePlant::from_tf(
        &hi_first(&from_roots(&[1.5])),
        &hi_first(&from_roots(&[1.2, 0.5])),
        0.01,
    )
    .unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [k0, k1] = inv.range();
    let run = inv
        .track("stable-inversion", k0, inv.inputs(k0, k1).unwrap())
        .unwrap();
    let note = run.note.expect("a note");
    assert!(
        note.contains("unstable") && note.contains("1.200000"),
        "{note}"
    );
    let b = inv.baseline(Baseline::Zpetc, k0, k1).unwrap();
    assert!(b.note.is_some());
    // A stable plant: no note.
    let plant = DiscretePlant::from_tf(
        &hi_first(&from_roots(&[1.5])),
        &hi_first(&from_roots(&[0.9, 0.5])),
        0.01,
    )
    .unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [k0, k1] = inv.range();
    let run = inv
        .track("stable-inversion", k0, inv.inputs(k0, k1).unwrap())
        .unwrap();
    assert!(run.note.is_none());
}

/// The discrete plant of issue 22, `(z - 1.5)(z + 0.4) / ((z - 1)^2 (z - 0.5))`, `dt = 0.01`:
/// two poles at `z = 1` (no finite static gain, not a huge one), the inverse rests at `u = 0`
/// after the move, and the comparison is honest: the bounded baselines are not marked diverged
/// (the limit is relative to the stable inverse's peak input), the causal one is, and no
/// baseline that does not track shows an error of 0.
#[test]
fn an_integrating_discrete_plant_compares_honestly() {
    let num = hi_first(&from_roots(&[1.5, -0.4]));
    let den = hi_first(&from_roots(&[1.0, 1.0, 0.5]));
    let plant = DiscretePlant::from_tf(&num, &den, 0.01).unwrap();
    assert_eq!(plant.poles_at_rest().unwrap(), 2);
    assert!(matches!(
        plant.dc_gain(),
        Err(stinv::plants::linear::LinearError::PoleAtRest { discrete: true })
    ));
    let traj = Trajectory::septic(1.0, 2.0, 0.0, 1.0).unwrap();
    let inv = plant.invert(&traj, &DiscreteOptions::default()).unwrap();
    let [k0, k1] = inv.range();
    let u = inv.inputs(k0, k1).unwrap();
    // At rest after the move: u = y_end / G(1) = 0 (to round-off of the peak).
    let peak = u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(
        u.last().unwrap().abs() < 1e-9 * peak,
        "{} of {peak}",
        u.last().unwrap()
    );
    assert!(inv.at(k1 + 1_000_000).u.abs() < 1e-9 * peak);
    let run = inv.track("stable-inversion", k0, u).unwrap();
    assert!(run.max_error < 1e-9, "{:e}", run.max_error);
    for kind in [Baseline::Zpetc, Baseline::Zmetc, Baseline::NpzIgnore] {
        let b = inv.baseline(kind, k0, k1).unwrap();
        assert!(b.diverged_at.is_none(), "{}: {:?}", b.name, b.diverged_at);
        assert!(b.max_error > 1e-6, "{}: {:e}", b.name, b.max_error);
    }
    let causal = inv.baseline(Baseline::Causal, k0, k1).unwrap();
    assert!(causal.diverged_at.is_some(), "{causal:?}");
    assert_eq!(causal.max_error, f64::INFINITY);
}

/// `inputs_at` (the closed form's affine input map for sorted times inside the window, the
/// general evaluation otherwise) against `u` of `points_at` and against the partial fractions,
/// on a uniform grid over `[-5, 8]` that runs through the tails and the move, at unsorted
/// times and outside the window. A zero fast against the move (`s = 10`: no cancellation in
/// the particular solution) gives the points' inputs to rounding; a zero at `s = 1` (the
/// particular solution's terms about `1e5` times the solution) gives inputs as close to the
/// truth as the points'. Either way the map was taken: its inputs differ from the points' in
/// the last bits.
#[test]
fn inputs_alone_match_the_points_and_the_truth() {
    let den = from_roots(&[-1.0, -2.0, -3.0]);
    let (traj, y) = septic_reference();
    let opts = InversionOptions {
        window: Some([-5.0, 8.0]),
        ..InversionOptions::default()
    };
    let grid: Vec<f64> = (0..=13_000).map(|k| -5.0 + k as f64 * 1e-3).collect();
    for zero in [10.0, 1.0] {
        let plant = LinearPlant::from_tf(&[-1.0, zero], &hi_first(&den)).unwrap();
        let inv = invert(&plant, &traj, &opts, &mut NoObserver).unwrap();
        let fast = inv.inputs_at(&grid).unwrap();
        let points = inv.points_at(&grid).unwrap();
        let peak = points.iter().fold(0.0f64, |m, p| m.max(p.u.abs()));
        let (mut apart, mut fast_truth, mut points_truth) = (0.0f64, 0.0f64, 0.0f64);
        for ((u, p), &t) in fast.iter().zip(&points).zip(&grid) {
            let exact = truth(-1.0, &[zero], &den, &y, t);
            apart = apart.max((u - p.u).abs());
            fast_truth = fast_truth.max((u - exact).abs());
            points_truth = points_truth.max((p.u - exact).abs());
        }
        assert!(apart > 0.0, "zero {zero}: the general path was taken");
        assert!(
            fast_truth <= 1e-9 * peak,
            "zero {zero}: inputs_at against the truth: {fast_truth:e} of a peak {peak}"
        );
        if zero == 10.0 {
            assert!(
                apart <= 1e-13 * peak,
                "zero {zero}: inputs_at against points_at: {apart:e} of a peak {peak}"
            );
        } else {
            assert!(
                fast_truth <= 3.0 * points_truth,
                "zero {zero}: inputs_at {fast_truth:e} from the truth, points_at {points_truth:e}"
            );
        }
        let odd = [7.5, -9.0, 1.5, 12.0, 1.2];
        let slow = inv.inputs_at(&odd).unwrap();
        for (u, &t) in slow.iter().zip(&odd) {
            assert_eq!(u.to_bits(), inv.eval(t).unwrap().u.to_bits(), "t = {t}");
        }
        assert!(inv.inputs_at(&[1.0, f64::NAN]).is_err());
    }
}
