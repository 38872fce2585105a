//! The discrete plant: construction, what it says by itself, its response to an input
//! sequence and the set-up of its bounded inverse.

use nalgebra::{DMatrix, DVector};

use super::inverse::DiscreteInverse;
use super::recursion::{row_major, InputCoefficients, Modes, Recursion};
use super::{sample_index, DiscreteOptions, MAX_SAMPLES};
use crate::linalg::split::Eigenvalue;
use crate::linalg::Split;
use crate::plants::linear::normal_form::LinearNormalForm;
use crate::plants::linear::{rest_state, LinearError, LinearPlant, StateSpace};
use crate::reference::Reference;

/// A discrete-time SISO plant `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`, sample
/// time `dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretePlant {
    pub(super) ss: StateSpace,
    pub(super) dt: f64,
    pub(super) nf: LinearNormalForm,
    /// The continuous plant this one samples through a zero-order hold
    /// ([`LinearPlant::discretize`]), `None` for a plant given in discrete time.
    pub(in crate::plants::linear) continuous: Option<Box<LinearPlant>>,
}

impl DiscretePlant {
    /// The plant of a state-space model with sample time `dt`.
    ///
    /// # Errors
    /// [`LinearError::InvalidDt`]; as [`LinearNormalForm::new`].
    pub fn new(ss: StateSpace, dt: f64) -> Result<Self, LinearError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(LinearError::InvalidDt { value: dt });
        }
        let nf = LinearNormalForm::discrete(&ss)?;
        Ok(Self {
            ss,
            dt,
            nf,
            continuous: None,
        })
    }

    /// The continuous plant this one was sampled from by [`LinearPlant::discretize`] (the
    /// zero-order hold of period `dt`), `None` for a plant given in discrete time. The states
    /// are the same coordinates.
    pub fn continuous(&self) -> Option<&LinearPlant> {
        self.continuous.as_deref()
    }

    /// The plant `G(z) = num(z) / den(z)` (highest power first) with sample time `dt`.
    ///
    /// # Errors
    /// As [`StateSpace::from_tf`] and [`DiscretePlant::new`].
    pub fn from_tf(num: &[f64], den: &[f64], dt: f64) -> Result<Self, LinearError> {
        Self::new(StateSpace::from_tf(num, den)?, dt)
    }

    /// The state-space model.
    pub fn state_space(&self) -> &StateSpace {
        &self.ss
    }

    /// The normal form.
    pub fn normal_form(&self) -> &LinearNormalForm {
        &self.nf
    }

    /// The sample time.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The delay `d`: `u[k]` first reaches `y[k + d]`.
    pub fn delay(&self) -> usize {
        self.nf.r
    }

    /// The zeros (eigenvalues of `Q`), sorted by real part.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn zeros(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        self.nf.zeros()
    }

    /// The poles (eigenvalues of `A`), sorted by real part.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn poles(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        self.ss.poles()
    }

    /// The static gain `G(1) = D + C (I - A)^{-1} B`.
    ///
    /// # Errors
    /// [`LinearError::PoleAtRest`] for a pole at `z = 1` (within `1e-6`, the accuracy of a
    /// double eigenvalue: a sampled double integrator's `I - A` is singular only to round-off,
    /// and its solve would give a huge finite gain); [`LinearError::Eigen`].
    pub fn dc_gain(&self) -> Result<f64, LinearError> {
        if self.poles_at_rest()? > 0 {
            return Err(LinearError::PoleAtRest { discrete: true });
        }
        let n = self.ss.n();
        let x = (DMatrix::identity(n, n) - self.ss.a())
            .lu()
            .solve(self.ss.b())
            .ok_or(LinearError::PoleAtRest { discrete: true })?;
        Ok(self.ss.d() + self.ss.c().dot(&x))
    }

    /// The number of poles at `z = 1` (integrators; within `1e-6`, see
    /// [`dc_gain`](Self::dc_gain)).
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn poles_at_rest(&self) -> Result<usize, LinearError> {
        Ok(crate::plants::linear::count_rest_poles(
            &self.poles()?,
            true,
        ))
    }

    /// The state at rest at the output `c`.
    ///
    /// # Errors
    /// [`LinearError::ZeroAtRest`].
    pub fn rest_state(&self, c: f64) -> Result<DVector<f64>, LinearError> {
        rest_state(&self.nf, c, true)
    }

    /// The response `y[k]` of the plant from the state `x0` to the inputs `u[0..]`, with the
    /// state after each step (`x[k]` for the `k`-th input).
    pub fn response(&self, x0: &DVector<f64>, u: &[f64]) -> Response {
        let n = self.ss.n();
        let (a, b, c, d) = (self.ss.a(), self.ss.b(), self.ss.c(), self.ss.d());
        let mut x = x0.clone();
        let mut next = DVector::zeros(n);
        let mut y = Vec::with_capacity(u.len());
        for &uk in u {
            y.push(c.dot(&x) + d * uk);
            a.mul_to(&x, &mut next);
            next.axpy(uk, b, 1.0);
            std::mem::swap(&mut x, &mut next);
        }
        Response { y, x_end: x }
    }

    /// The bounded inverse of `reference` sampled at `t_k = k dt`.
    ///
    /// # Errors
    /// [`LinearError::InvalidOption`]; [`LinearError::Split`] for a zero on (or within
    /// `hyperbolicity_tol` of) the unit circle; [`LinearError::ZeroAtRest`];
    /// [`LinearError::Reference`] for a non-finite sample; [`LinearError::TooManySamples`].
    pub fn invert<R: Reference + Clone>(
        &self,
        reference: &R,
        opts: &DiscreteOptions,
    ) -> Result<DiscreteInverse<R>, LinearError> {
        self.invert_with(reference, opts, true)
    }

    /// [`invert`](Self::invert), with the fused kernel allowed or not (the general passes
    /// always: the test that both paths agree).
    pub(super) fn invert_with<R: Reference + Clone>(
        &self,
        reference: &R,
        opts: &DiscreteOptions,
        allow_fused: bool,
    ) -> Result<DiscreteInverse<R>, LinearError> {
        opts.validate()?;
        if let Some(dt) = reference.sample_time() {
            if (dt - self.dt).abs() > 1e-12 * self.dt {
                return Err(LinearError::Reference(
                    crate::reference::ReferenceError::SequenceDt {
                        sequence: dt,
                        plant: self.dt,
                    }
                    .to_string(),
                ));
            }
        }
        let d = self.nf.r;
        let m = self.nf.m();
        let (t0, tf) = reference.transition();
        let (c0, c1) = reference.rest();
        let ka = sample_index((t0 / self.dt).floor(), "t0 / dt")? - d as i64;
        let kb = sample_index((tf / self.dt).ceil(), "tf / dt")?;
        let count = (kb - ka + 1 + d as i64) as u64;
        if count > MAX_SAMPLES {
            return Err(LinearError::TooManySamples {
                samples: count,
                max: MAX_SAMPLES,
            });
        }
        let mut y = Vec::with_capacity(count as usize);
        reference.sample_uniform(ka as f64 * self.dt, self.dt, count as usize, &mut y);
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(LinearError::Reference(format!(
                "y_d({}) = {} is not finite",
                (ka + i as i64) as f64 * self.dt,
                y[i]
            )));
        }
        let split = if m == 0 {
            None
        } else {
            Some(Split::discrete(&self.nf.q, opts.hyperbolicity_tol).map_err(LinearError::Split)?)
        };
        let eta0 = self.nf.equilibrium(c0, true)?;
        let eta1 = self.nf.equilibrium(c1, true)?;
        let modes = Modes::new(split.as_ref(), m);
        let ns = modes.ns;
        let len = (kb - ka + 1) as usize;
        let z0 = modes.to_modal(&eta0);
        let z1 = modes.to_modal(&eta1);
        // Modal forcing at sample j (index into y): F (y[j], y[j+1] - y[j], .., y[j + d] - y[j])
        // with F = T^{-1} [R | b] on the samples' differences (m x (d + 1)), stored row-major.
        let (window, rb) = self.nf.window_coefficients();
        let fm = &modes.t_inv * rb;
        let f_rows: Vec<f64> = (0..m)
            .flat_map(|i| (0..=d).map(move |k| (i, k)))
            .map(|(i, k)| fm[(i, k)])
            .collect();
        let ls = row_major(&modes.ls);
        let lu_inv = row_major(&modes.lu_inv);
        // The inputs: u = window . (y[j], y[j+1] - y[j], ..) + (T^T u_eta) . z.
        let ut = modes.t.tr_mul(&self.nf.u_eta);
        let (ut_s, ut_u) = ut.as_slice().split_at(ns);
        let coef = InputCoefficients {
            window: window.as_slice(),
            ut_s,
            ut_u,
        };
        let recursion = Recursion {
            y: &y,
            len,
            d1: d + 1,
            f_rows: &f_rows,
            ls: &ls,
            lu_inv: &lu_inv,
            z0_s: &z0.as_slice()[..ns],
            z1_u: &z1.as_slice()[ns..],
            coef: &coef,
        };
        let (zs, zu, u) = if allow_fused {
            recursion.run()
        } else {
            recursion.general()
        };
        // The automatic output range: until the tails decayed to tail_tol.
        // Refused rather than cut when a zero near the unit circle needs a longer tail than
        // max_tail_samples: an output range that ends before the tail has decayed is not the
        // inverse (fed through the plant from rest, it misses).
        let radius = |e: &Eigenvalue| e.re.hypot(e.im);
        let zeros = split.as_ref().map_or(&[][..], |s| &s.eigenvalues[..]);
        let slowest_stable = zeros[..ns]
            .iter()
            .max_by(|a, b| radius(a).total_cmp(&radius(b)));
        let slowest_unstable = zeros[ns..]
            .iter()
            .min_by(|a, b| radius(a).total_cmp(&radius(b)));
        let pad = |zero: Option<&Eigenvalue>, before: bool| -> Result<i64, LinearError> {
            let Some(z) = zero else { return Ok(0) };
            let rate = if before { 1.0 / radius(z) } else { radius(z) };
            if !(rate > 0.0 && rate < 1.0) {
                return Ok(1);
            }
            let need = (opts.tail_tol.ln() / rate.ln()).ceil().max(0.0);
            if need > opts.max_tail_samples as f64 {
                return Err(LinearError::TailTooLong {
                    re: z.re,
                    im: z.im,
                    samples: need,
                    max: opts.max_tail_samples,
                    tail_tol: opts.tail_tol,
                    before,
                });
            }
            Ok(need as i64)
        };
        let range = [
            ka - pad(slowest_unstable, true)?,
            kb + pad(slowest_stable, false)?.max(d as i64),
        ];
        Ok(DiscreteInverse {
            plant: self.clone(),
            reference: reference.clone(),
            ka,
            kb,
            y,
            zs,
            zu,
            u,
            z0,
            z1,
            modes,
            rest: (c0, c1),
            range,
        })
    }
}

/// The response of a discrete plant to an input sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// `y[k]`, one per input.
    pub y: Vec<f64>,
    /// The state after the last input.
    pub x_end: DVector<f64>,
}
