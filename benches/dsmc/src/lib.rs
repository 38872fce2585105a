//! stinv and dsmc side by side on the plant of issue 22, `G(s) = (1 - s)/((s+1)(s+2)(s+3))`,
//! tracking the septic move from 0 to 1 over `[0, 3]` s, sampled at 13,001 times on
//! `[-5, 8]` s (`dt = 1 ms`), against the closed-form truth ([`truth`]).

use dsmc::feedforward::ptc::ReferenceSignal;
use dsmc::laplace_transform::StableInverseError;
use stinv::inversion::{invert, InversionError, InversionOptions, NoObserver};
use stinv::plants::linear::{LinearError, LinearPlant};
use stinv::reference::{ReferenceError, Trajectory};

/// The numerator `1 - s` (highest power first).
pub const NUM: [f64; 2] = [-1.0, 1.0];
/// The denominator `(s+1)(s+2)(s+3)`.
pub const DEN: [f64; 4] = [1.0, 6.0, 11.0, 6.0];
/// The move: `[T0, TF]` s, height 1.
pub const T0: f64 = 0.0;
/// The end of the move.
pub const TF: f64 = 3.0;
/// The sampled window and its number of samples.
pub const WINDOW: [f64; 2] = [-5.0, 8.0];
/// 13,001 samples: `dt = 1 ms`.
pub const SAMPLES: usize = 13_001;

/// The sample times `-5 + k 1e-3`.
pub fn times() -> Vec<f64> {
    let dt = (WINDOW[1] - WINDOW[0]) / (SAMPLES - 1) as f64;
    (0..SAMPLES).map(|k| WINDOW[0] + k as f64 * dt).collect()
}

/// The errors of either side.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// stinv's plant.
    #[error("stinv plant: {0}")]
    Plant(#[from] LinearError),
    /// stinv's reference.
    #[error("stinv reference: {0}")]
    Reference(#[from] ReferenceError),
    /// stinv's inversion.
    #[error("stinv inversion: {0}")]
    Inversion(#[from] InversionError),
    /// dsmc's stable inverse.
    #[error("dsmc: {0}")]
    Dsmc(#[from] StableInverseError),
}

/// stinv's set-up: the plant from its coefficients and its stable inverse (no replay).
pub fn stinv_setup() -> Result<stinv::inversion::StableInverse<LinearPlant, Trajectory>, BenchError>
{
    let plant = LinearPlant::from_tf(&NUM, &DEN)?;
    let traj = Trajectory::septic(T0, TF, 0.0, 1.0)?;
    let opts = InversionOptions {
        replay: false,
        window: Some(WINDOW),
        ..InversionOptions::default()
    };
    Ok(invert(&plant, &traj, &opts, &mut NoObserver)?)
}

/// stinv's `u_d` at `times` after [`stinv_setup`].
pub fn stinv_samples(times: &[f64]) -> Result<Vec<f64>, BenchError> {
    let inv = stinv_setup()?;
    Ok(inv.inputs_at(times)?)
}

/// dsmc's set-up: the transfer function, the septic (smoothstep of smoothness 3) and its state
/// reference `xi_d = N(0)/N(s) y_d`, `.., xi_d'''` (bilateral, closed form). The plant given to
/// dsmc is `N(s)/s^4`: the state reference depends on `N` alone, and four states give the
/// derivatives that `u_d = D(s) xi_d / N(0)` needs.
pub fn dsmc_setup() -> Result<dsmc::feedforward::ptc::StateReference<f64>, BenchError> {
    let plant = dsmc::TransferFunction::continuous(&NUM, &[1.0, 0.0, 0.0, 0.0, 0.0]);
    let y_d = dsmc::trajectory::smoothstep::piecewise(1.0, TF - T0, T0, 3);
    Ok(y_d.to_state_reference(&plant)?)
}

/// dsmc's `u_d = D(s) xi_d / N(0)` at `times` after [`dsmc_setup`].
pub fn dsmc_samples(times: &[f64]) -> Result<Vec<f64>, BenchError> {
    let reference = dsmc_setup()?;
    let n0 = NUM[NUM.len() - 1];
    Ok(times
        .iter()
        .map(|&t| {
            let x = reference.state(t);
            (x[3] * DEN[0] + x[2] * DEN[1] + x[1] * DEN[2] + x[0] * DEN[3]) / n0
        })
        .collect())
}

/// The septic `p(t) = x^4 (35 - 84 x + 70 x^2 - 20 x^3)`, `x = (t - T0)/(TF - T0)`, and its
/// derivatives `p^(k)(t)`, `k = 0..=7`.
fn septic_derivatives(t: f64) -> [f64; 8] {
    let d = TF - T0;
    // Ascending coefficients in x.
    let mut c = [0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0];
    let x = (t - T0) / d;
    let mut out = [0.0; 8];
    for (k, o) in out.iter_mut().enumerate() {
        let v = c.iter().rev().fold(0.0, |acc, ci| acc * x + ci);
        *o = v / d.powi(k as i32);
        // Differentiate in x.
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

/// The exact `u_d(t)`, by hand. `u = D(s) v` with `v = y/(1 - s)`: the bounded solution of
/// `v' = v - y` is anti-causal, `v(t) = int_t^inf e^(t - s) y(s) ds`. After the move `v = 1`
/// and `u = D(0) = 6`. On the move, integrating by parts, `v = S(t) + (1 - S(TF)) e^(t - TF)`
/// with `S = sum_k p^(k)`, so `u = D(d/dt) S + D(1) (1 - S(TF)) e^(t - TF)`, `D(1) = 24`.
/// Before it `v = v(T0) e^(t - T0)` and `u = 24 v(T0) e^(t - T0)`.
pub fn truth(t: f64) -> f64 {
    let s = |t: f64| septic_derivatives(t).iter().sum::<f64>();
    // D(d/dt) S = S''' + 6 S'' + 11 S' + 6 S, S^(j) = sum_{k >= j} p^(k).
    let ds = |t: f64| {
        let p = septic_derivatives(t);
        let sj = |j: usize| p[j..].iter().sum::<f64>();
        sj(3) + 6.0 * sj(2) + 11.0 * sj(1) + 6.0 * sj(0)
    };
    let c = 1.0 - s(TF);
    if t >= TF {
        6.0
    } else if t >= T0 {
        ds(t) + 24.0 * c * (t - TF).exp()
    } else {
        24.0 * (s(T0) + c * (T0 - TF).exp()) * (t - T0).exp()
    }
}

/// The largest error of `u` (at [`times`]) against [`truth`], relative to the truth's peak.
pub fn relative_error(u: &[f64]) -> f64 {
    let ts = times();
    let peak = ts.iter().fold(0.0f64, |m, &t| m.max(truth(t).abs()));
    ts.iter()
        .zip(u)
        .fold(0.0f64, |m, (&t, &v)| m.max((v - truth(t)).abs()))
        / peak
}
