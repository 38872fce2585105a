//! Fujimoto's multirate perfect tracking control (PTC; Fujimoto, Hori and Kawamura, IEEE
//! Trans. Ind. Electron. 48(3), 2001) as a baseline for a sampled continuous plant.
//!
//! The continuous plant `x' = A x + b u`, `y = c x + d u` of order `n` is driven through a
//! zero-order hold of period `T_u` (the input period); its state is matched at the frame
//! period `T_r = n T_u`. Over one frame, with `A_s = e^(A T_u)` and
//! `b_s = int_0^T_u e^(A s) b ds`,
//!
//! `x[i+1] = A_s^n x[i] + B_bar u_vec[i]`, `B_bar = [A_s^(n-1) b_s, .., A_s b_s, b_s]`,
//!
//! and `B_bar` (`n x n`) is invertible when `(A, b)` is controllable (at `T_u`). The
//! feedforward of frame `i` is
//!
//! `u_vec[i] = B_bar^(-1) (x_d((i+1) T_r) - A_s^n x_d(i T_r))`,
//!
//! its `n` entries applied in turn over the frame, so that the state equals `x_d` at every
//! frame instant exactly; between them the output deviates from `y_d`, less as `T_u` shrinks (as
//! `T_u^3` for a third-order plant of relative degree 2, measured). PTC needs a desired *state* trajectory that the plant can follow: here the
//! continuous stable inverse's `x_d(t)` (bounded for a non-minimum-phase plant). So stinv's
//! PTC is: stable inverse, `x_d` at the frame instants, the multirate input
//! ([`DiscreteInverse::ptc`]).

use nalgebra::{DMatrix, DVector, Dyn, LU};

use super::discrete::{sample_count, BaselineResult, DiscreteInverse};
use super::{LinearError, LinearPlant};
use crate::inversion::{invert, InversionOptions, NoObserver};
use crate::reference::Reference;

/// The largest condition number of `B_bar` (rows equilibrated) that [`LinearPlant::ptc`]
/// accepts: past it the pair `(A, b)` is taken as uncontrollable
/// ([`LinearError::Uncontrollable`]), since the inputs would carry fewer than 4 correct digits.
pub const PTC_MAX_CONDITION: f64 = 1e12;

/// The multirate feedforward of a continuous plant held at the period `T_u`
/// ([`LinearPlant::ptc`]): over one frame `x[i+1] = A_s^n x[i] + B_bar u_vec[i]`, and
/// `u_vec[i] = B_bar^-1 (x_d((i+1) T_r) - A_s^n x_d(i T_r))`.
#[derive(Debug, Clone)]
pub struct Ptc {
    t_u: f64,
    a_s: DMatrix<f64>,
    b_s: DVector<f64>,
    a_n: DMatrix<f64>,
    b_bar: DMatrix<f64>,
    lu: LU<f64, Dyn, Dyn>,
    condition: f64,
    c: DVector<f64>,
    d: f64,
}

impl LinearPlant {
    /// Fujimoto's multirate perfect tracking control at the input period `t_u`: `A_s`, `b_s`
    /// (the blocks of `exp([[A, b], [0, 0]] t_u)`, exact), `A_s^n` and
    /// `B_bar = [A_s^(n-1) b_s, .., A_s b_s, b_s]`.
    ///
    /// ```
    /// use stinv::plants::linear::LinearPlant;
    /// // b / (s + a), n = 1: u = (x1 - e^(-a T) x0) a / (b (1 - e^(-a T))) for y = x.
    /// let g = LinearPlant::from_tf(&[2.0], &[1.0, 3.0]).unwrap();
    /// let ptc = g.ptc(0.1).unwrap();
    /// let c = g.state_space().c()[0];
    /// let u = ptc.inputs(&[vec![0.0], vec![1.0 / c]]);
    /// let want = 3.0 / (2.0 * (1.0 - (-0.3f64).exp()));
    /// assert!((u[0] - want).abs() < 1e-12 * want);
    /// ```
    ///
    /// # Errors
    /// [`LinearError::InvalidDt`] for a `t_u` that is not finite and positive;
    /// [`LinearError::DiscretizationOverflow`] when `e^(A t_u)` overflows;
    /// [`LinearError::Uncontrollable`] when `B_bar`, its rows equilibrated, has a condition
    /// number above [`PTC_MAX_CONDITION`] (or is singular).
    pub fn ptc(&self, t_u: f64) -> Result<Ptc, LinearError> {
        if !(t_u.is_finite() && t_u > 0.0) {
            return Err(LinearError::InvalidDt { value: t_u });
        }
        let ss = self.state_space();
        let n = ss.n();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(ss.a() * t_u));
        m.view_mut((0, n), (n, 1)).copy_from(&(ss.b() * t_u));
        let e = m.exp();
        let a_s = e.view((0, 0), (n, n)).into_owned();
        let b_s = e.view((0, n), (n, 1)).column(0).into_owned();
        if a_s.iter().chain(b_s.iter()).any(|v| !v.is_finite()) {
            return Err(LinearError::DiscretizationOverflow { dt: t_u });
        }
        // Columns n-1 .. 0: b_s, A_s b_s, .., A_s^(n-1) b_s; A_s^n after them.
        let mut b_bar = DMatrix::zeros(n, n);
        let mut col = b_s.clone();
        for j in (0..n).rev() {
            b_bar.set_column(j, &col);
            col = &a_s * col;
        }
        let mut a_n = DMatrix::identity(n, n);
        for _ in 0..n {
            a_n = &a_s * a_n;
        }
        let condition = equilibrated_condition(&b_bar);
        let uncontrollable = LinearError::Uncontrollable {
            condition,
            limit: PTC_MAX_CONDITION,
            t_u,
            n,
        };
        if condition.is_nan() || condition > PTC_MAX_CONDITION {
            return Err(uncontrollable);
        }
        let lu = b_bar.clone().lu();
        if !lu.is_invertible() {
            return Err(uncontrollable);
        }
        Ok(Ptc {
            t_u,
            a_s,
            b_s,
            a_n,
            b_bar,
            lu,
            condition,
            c: ss.c().clone(),
            d: ss.d(),
        })
    }
}

/// The 2-norm condition number of `m` with each row divided by its largest entry (invariant
/// under the scaling of the states); infinite for a zero row or a singular matrix.
fn equilibrated_condition(m: &DMatrix<f64>) -> f64 {
    let mut s = m.clone();
    for mut row in s.row_iter_mut() {
        let scale = row.amax();
        if scale.is_nan() || scale <= 0.0 {
            return f64::INFINITY;
        }
        row /= scale;
    }
    let sv = s.singular_values();
    let max = sv.max();
    let min = sv.min();
    if min > 0.0 {
        max / min
    } else {
        f64::INFINITY
    }
}

impl Ptc {
    /// The input period `T_u`.
    pub fn period(&self) -> f64 {
        self.t_u
    }

    /// The samples per frame: the plant's order `n` (the frame period is `n T_u`).
    pub fn frame(&self) -> usize {
        self.b_s.len()
    }

    /// `A_s = e^(A T_u)`.
    pub fn a_s(&self) -> &DMatrix<f64> {
        &self.a_s
    }

    /// `b_s = int_0^T_u e^(A s) b ds`.
    pub fn b_s(&self) -> &DVector<f64> {
        &self.b_s
    }

    /// `B_bar = [A_s^(n-1) b_s, .., A_s b_s, b_s]`.
    pub fn b_bar(&self) -> &DMatrix<f64> {
        &self.b_bar
    }

    /// The condition number of `B_bar` with its rows equilibrated.
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// The inputs of the frames between consecutive desired states `x_d[i]` (the state at
    /// the frame instants, `frames.len() - 1` frames): `n` inputs a frame,
    /// `u_vec[i] = B_bar^(-1) (x_d[i+1] - A_s^n x_d[i])`.
    ///
    /// # Panics
    /// Never for states of the plant's order; a state of another length is a programming
    /// error (it panics in the matrix product).
    pub fn inputs(&self, frames: &[Vec<f64>]) -> Vec<f64> {
        let n = self.frame();
        let mut u = Vec::with_capacity(frames.len().saturating_sub(1) * n);
        for w in frames.windows(2) {
            let x0 = DVector::from_column_slice(&w[0]);
            let x1 = DVector::from_column_slice(&w[1]);
            let rhs = x1 - &self.a_n * x0;
            // The LU is invertible (checked in `LinearPlant::ptc`).
            let v = self
                .lu
                .solve(&rhs)
                .unwrap_or_else(|| DVector::from_element(n, f64::NAN));
            u.extend(v.iter());
        }
        u
    }

    /// The continuous plant under the held inputs `u` from `x0`, exactly at the samples
    /// `k T_u`: the states `x[k]` (before input `k`, `u.len() + 1` of them) and the outputs
    /// `y[k] = c x[k] + d u[k]`.
    pub fn response(&self, x0: &[f64], u: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut x = DVector::from_column_slice(x0);
        let mut states = Vec::with_capacity(u.len() + 1);
        let mut y = Vec::with_capacity(u.len());
        for &v in u {
            y.push(self.c.dot(&x) + self.d * v);
            states.push(x.iter().copied().collect());
            x = &self.a_s * x + &self.b_s * v;
        }
        states.push(x.iter().copied().collect());
        (states, y)
    }
}

impl<R: Reference + Clone> DiscreteInverse<R> {
    /// Multirate perfect tracking control ([`Ptc`]) of the continuous plant this discrete
    /// plant samples, over the samples `k = first ..= last`: the continuous stable inverse's
    /// `x_d` at the frame instants `(first + i n) dt`, the multirate input held for `dt`
    /// (the last frame cut at `last`), fed through the continuous plant from
    /// `x_d(first dt)` and compared with `y_d` at the samples. The result's
    /// [`note`](BaselineResult::note) names the frame and the condition of `B_bar` (and the
    /// plant's instability, as for the other baselines).
    ///
    /// # Errors
    /// [`LinearError::NotSampled`] for a plant given in discrete time (no continuous model);
    /// as [`LinearPlant::ptc`] ([`LinearError::Uncontrollable`]);
    /// [`LinearError::PtcInverse`] when the continuous stable inverse fails (a zero on the
    /// imaginary axis, say); [`LinearError::TooManySamples`].
    pub fn ptc(
        &self,
        first: i64,
        last: i64,
        options: &InversionOptions,
    ) -> Result<BaselineResult, LinearError> {
        let dt = self.plant().dt();
        let continuous = self
            .plant()
            .continuous()
            .ok_or(LinearError::NotSampled { dt })?;
        let ptc = continuous.ptc(dt)?;
        let n = ptc.frame();
        let count = sample_count(first, last)? as usize;
        let inverse = invert(continuous, &self.reference, options, &mut NoObserver)
            .map_err(|e| LinearError::PtcInverse(Box::new(e)))?;
        let frames = count.div_ceil(n);
        let times: Vec<f64> = (0..=frames)
            .map(|i| (first + (i * n) as i64) as f64 * dt)
            .collect();
        let points = inverse
            .points_at(&times)
            .map_err(|e| LinearError::PtcInverse(Box::new(e)))?;
        let xd: Vec<Vec<f64>> = points
            .iter()
            .map(|p| p.x.iter().copied().collect())
            .collect();
        let mut u = ptc.inputs(&xd);
        u.truncate(count);
        let (_, y) = ptc.response(&xd[0], &u);
        let mut max = 0.0f64;
        let mut sum = 0.0f64;
        let mut diverged_at = None;
        for (i, yk) in y.iter().enumerate() {
            let e = (yk - self.y(first + i as i64)).abs();
            if !(e.is_finite() && u[i].is_finite()) {
                diverged_at = Some((first + i as i64) as f64 * dt);
                break;
            }
            max = max.max(e);
            sum += e * e;
        }
        let unstable = self.plant().unstable_note()?;
        let mut note = format!(
            "ptc (Fujimoto's multirate perfect tracking control): the input held for T_u = dt = {dt}, the state matched to the continuous stable inverse's x_d every n = {n} samples (frames of {} s from the first sample, started at x_d); between the frame instants y deviates from y_d (falling with T_u); cond(B_bar) = {:.3e}",
            n as f64 * dt,
            ptc.condition()
        );
        if let Some(text) = unstable {
            note = format!("{text}. {note}");
        }
        let (max_error, rms_error) = if diverged_at.is_some() {
            (f64::INFINITY, f64::INFINITY)
        } else {
            (max, (sum / y.len().max(1) as f64).sqrt())
        };
        Ok(BaselineResult {
            name: "ptc".to_string(),
            first,
            u_max: u.iter().fold(0.0f64, |a, v| a.max(v.abs())),
            u,
            y,
            max_error,
            rms_error,
            diverged_at,
            note: Some(note),
        })
    }
}
