//! The result of [`invert_vector`](super::invert_vector): the internal state on the window,
//! the tails outside, and the input, state and outputs at any time.

use nalgebra::{DMatrix, DVector};

use super::collocation::{Basis, Nodal};
use crate::inversion::{round_grid, InversionError};
use crate::linalg::Split;
use crate::plants::linear::mimo::MimoSamples;
use crate::reference::Reference;
use crate::system::{Jet, VectorNormalForm};

/// The most samples of one evaluation.
const MAX_SAMPLES: usize = 10_000_000;

/// The largest `|t|` evaluated (s): beyond, the times' own round-off exceeds any step.
const MAX_TIME: f64 = 1e15;

/// A tail along a linearised manifold: `w(t) = w* + T exp(L (t - t_end)) z` with the
/// exponential's decay rate `rate` (`min |Re lambda|`).
#[derive(Debug, Clone)]
struct Tail {
    rest: DVector<f64>,
    columns: DMatrix<f64>,
    block: DMatrix<f64>,
    z: DVector<f64>,
    from: f64,
    rate: f64,
}

impl Tail {
    fn at(&self, t: f64) -> DVector<f64> {
        let h = t - self.from;
        if self.z.is_empty() || (h.abs() * self.rate > 745.0) {
            return self.rest.clone();
        }
        &self.rest + &self.columns * ((&self.block * h).exp() * &self.z)
    }
}

/// Everything [`VectorInverse::new`] is built from.
pub(super) struct Parts<S, R> {
    pub(super) system: S,
    pub(super) refs: Vec<R>,
    pub(super) degrees: Vec<usize>,
    pub(super) window: [f64; 2],
    pub(super) transition: (f64, f64),
    pub(super) basis: Basis,
    pub(super) nodal: Option<Nodal>,
    pub(super) w0: DVector<f64>,
    pub(super) w1: DVector<f64>,
    pub(super) split0: Split<nalgebra::Dyn>,
    pub(super) split1: Split<nalgebra::Dyn>,
    pub(super) note: Option<String>,
    pub(super) check_dt: f64,
}

/// The exact stable inverse of a plant with several outputs: sample it with
/// [`VectorInverse::sample`] or [`VectorInverse::sample_at`].
#[derive(Debug, Clone)]
pub struct VectorInverse<S, R> {
    system: S,
    refs: Vec<R>,
    degrees: Vec<usize>,
    window: [f64; 2],
    transition: (f64, f64),
    basis: Basis,
    nodal: Option<Nodal>,
    before: Option<Tail>,
    after: Option<Tail>,
    note: Option<String>,
    check_dt: f64,
}

impl<S: VectorNormalForm, R: Reference> VectorInverse<S, R> {
    pub(super) fn new(p: Parts<S, R>) -> Result<Self, InversionError> {
        let (before, after) = match &p.nodal {
            None => (None, None),
            Some(nodal) => {
                let dim = nodal.dim;
                let g = nodal.values.len() / dim;
                let first = DVector::from_column_slice(&nodal.values[..dim]);
                let last = DVector::from_column_slice(&nodal.values[(g - 1) * dim..]);
                let before = Tail {
                    z: p.split0.unstable_rows() * (&first - &p.w0),
                    rest: p.w0.clone(),
                    columns: p.split0.unstable_columns(),
                    block: p.split0.unstable_block(),
                    from: p.window[0],
                    rate: p.split0.slowest_unstable_rate().unwrap_or(0.0),
                };
                let after = Tail {
                    z: p.split1.stable_rows() * (&last - &p.w1),
                    rest: p.w1.clone(),
                    columns: p.split1.stable_columns(),
                    block: p.split1.stable_block(),
                    from: p.window[1],
                    rate: p.split1.slowest_stable_rate().unwrap_or(0.0),
                };
                (Some(before), Some(after))
            }
        };
        Ok(Self {
            system: p.system,
            refs: p.refs,
            degrees: p.degrees,
            window: p.window,
            transition: p.transition,
            basis: p.basis,
            nodal: p.nodal,
            before,
            after,
            note: p.note,
            check_dt: p.check_dt,
        })
    }

    /// The plant.
    pub fn system(&self) -> &S {
        &self.system
    }

    /// The references, one per output.
    pub fn references(&self) -> &[R] {
        &self.refs
    }

    /// The window of the collocation (and where results are shown by default).
    pub fn window(&self) -> [f64; 2] {
        self.window
    }

    /// The union `(min t0_i, max tf_i)` of the references' transitions.
    pub fn transition(&self) -> (f64, f64) {
        self.transition
    }

    /// Newton iterations over all meshes (0 without internal state).
    pub fn iterations(&self) -> usize {
        self.nodal.as_ref().map_or(0, |n| n.iterations)
    }

    /// The number of collocation pieces (0 without internal state).
    pub fn pieces(&self) -> usize {
        self.nodal.as_ref().map_or(0, |n| n.edges.len() - 1)
    }

    /// The largest residual of the collocation equations at the last Newton step.
    pub fn residual(&self) -> f64 {
        self.nodal.as_ref().map_or(0.0, |n| n.residual)
    }

    /// A remark on the window, if any.
    pub fn note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// The references' jets at `t`.
    fn jets(&self, t: f64) -> Vec<Jet> {
        self.refs
            .iter()
            .zip(&self.degrees)
            .map(|(r, &d)| r.jet(t, d))
            .collect()
    }

    /// The internal state at `t`: the collocation polynomial on the window, the tails outside.
    pub fn internal_at(&self, t: f64) -> DVector<f64> {
        let mut row = vec![0.0; self.basis.degree() + 1];
        self.internal_with(t, &mut row)
    }

    /// [`VectorInverse::internal_at`] with the interpolation's work space `row`.
    fn internal_with(&self, t: f64, row: &mut [f64]) -> DVector<f64> {
        let Some(nodal) = &self.nodal else {
            return DVector::zeros(0);
        };
        if t < self.window[0] {
            if let Some(tail) = &self.before {
                return tail.at(t);
            }
        }
        if t > self.window[1] {
            if let Some(tail) = &self.after {
                return tail.at(t);
            }
        }
        nodal.at(&self.basis, t, row)
    }

    /// The inverse on the grid `a, a + dt, ..` rounded to `dt` ([`round_grid`]) over the
    /// window.
    ///
    /// # Errors
    /// As [`VectorInverse::sample_range`].
    pub fn sample(&self, dt: f64) -> Result<MimoSamples, InversionError> {
        self.sample_range(dt, self.window)
    }

    /// [`VectorInverse::sample`] over `[a, b]`.
    ///
    /// # Errors
    /// [`InversionError::InvalidOption`] for a bad `dt`; as [`VectorInverse::sample_at`].
    pub fn sample_range(&self, dt: f64, [a, b]: [f64; 2]) -> Result<MimoSamples, InversionError> {
        let times = round_grid(a, b, dt)?;
        self.sample_at(&times)
    }

    /// The inverse at the times `t`: `u_d`, `y_d`, `x_d` and the internal state, one row per
    /// time.
    ///
    /// # Errors
    /// [`InversionError::InvalidTime`] for a time that is not finite or beyond `1e15` s;
    /// [`InversionError::TooManySamples`] for more than ten million times;
    /// [`InversionError::System`] where the plant cannot be evaluated.
    pub fn sample_at(&self, t: &[f64]) -> Result<MimoSamples, InversionError> {
        check_times(t)?;
        let m = self.system.outputs();
        let mut out = MimoSamples::zeros(
            t.len(),
            m,
            self.system.state_dim(),
            self.system.internal_dim(),
        );
        let mut row = vec![0.0; self.basis.degree() + 1];
        for &ti in t {
            let w = self.internal_with(ti, &mut row);
            let jets = self.jets(ti);
            let (_, u) = self.system.internal(&w, &jets)?;
            let x = self.system.full_state(&w, &jets);
            let y = DVector::from_iterator(m, jets.iter().map(|j| j.d(0)));
            out.push(ti, &u, &y, &x, &w);
        }
        Ok(out)
    }

    /// The largest `|u_i|` of each input on the grid of `check_dt` over the window.
    ///
    /// # Errors
    /// As [`VectorInverse::sample`].
    pub fn u_max(&self) -> Result<Vec<f64>, InversionError> {
        let times = round_grid(self.window[0], self.window[1], self.check_dt)?;
        check_times(&times)?;
        // The inputs alone: no states are built.
        let mut peak = vec![0.0f64; self.system.outputs()];
        let mut row = vec![0.0; self.basis.degree() + 1];
        for &t in &times {
            let w = self.internal_with(t, &mut row);
            let (_, u) = self.system.internal(&w, &self.jets(t))?;
            for (p, v) in peak.iter_mut().zip(u.iter()) {
                *p = p.max(v.abs());
            }
        }
        Ok(peak)
    }
}

/// At most ten million times, each finite and within `1e15` s.
fn check_times(t: &[f64]) -> Result<(), InversionError> {
    if t.len() > MAX_SAMPLES {
        return Err(InversionError::TooManySamples {
            samples: t.len(),
            max: MAX_SAMPLES,
        });
    }
    match t.iter().find(|v| !(v.is_finite() && v.abs() <= MAX_TIME)) {
        Some(&bad) => Err(InversionError::InvalidTime { t: bad }),
        None => Ok(()),
    }
}
