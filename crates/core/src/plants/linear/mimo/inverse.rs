//! The exact stable inverse of a square linear plant, continuous or discrete, for one
//! reference per output.
//!
//! Continuous time: the bounded solution of the zero dynamics `eta' = Q eta + R xi + b y^(r)`
//! by exponential convolution ([`Modal`]): the stable modes causal, the unstable ones
//! anti-causal, exact outside the transitions (where the references rest), with
//! Gauss-Legendre quadrature inside; no iteration, no integrator tolerance. Discrete time: the
//! same split as recursions, the stable modes forward from the initial rest and the unstable
//! ones backward from the final rest, exact.

use nalgebra::{DMatrix, DVector};

use super::super::exact::Polynomial;
use super::super::modal::{Modal, MAX_STEPS};
use super::super::LinearError;
use super::{MimoPlant, MimoSamples};
use crate::inversion::{round_grid, InversionOptions};
use crate::linalg::split::Split;
use crate::reference::{check_reference, Reference};

/// The most samples of one evaluation.
pub const MAX_SAMPLES: usize = 10_000_000;

/// The exact stable inverse of a [`MimoPlant`] for the references `refs` (one per output, in
/// the order of the outputs): sample it with [`MimoInverse::sample`] or
/// [`MimoInverse::sample_at`].
#[derive(Debug, Clone)]
pub struct MimoInverse<R> {
    plant: MimoPlant,
    refs: Vec<R>,
    /// The union of the references' transitions.
    transition: (f64, f64),
    /// The shortest transition of a moving reference (the quadrature step's scale).
    shortest: f64,
    /// Where results are shown by default.
    window: [f64; 2],
    /// The continuous modal form (`None` for a discrete plant).
    modal: Option<Modal>,
    /// The discrete split (`None` for a continuous plant).
    split: Option<Split<nalgebra::Dyn>>,
    /// The grid spacing of [`MimoInverse::u_max`] (s).
    check_dt: f64,
}

impl MimoPlant {
    /// The exact stable inverse for the references `refs`, one per output (each with its own
    /// transition: the window covers all of them). Uses `opts.hyperbolicity_tol`, and for the
    /// default window `opts.window`/`opts.padding`, `opts.tail_tol`, `opts.max_padding`.
    ///
    /// # Errors
    /// [`LinearError::ReferenceCount`] for a number of references other than `m`;
    /// [`LinearError::Reference`] naming the output whose reference is not smooth enough for its
    /// relative degree (or a sample sequence of another `dt`); [`LinearError::Split`] for a
    /// zero on (or near) the imaginary axis (the unit circle); [`LinearError::InvalidOption`]
    /// for invalid options; [`LinearError::TooManySamples`] when a transition would need more
    /// than [`MAX_STEPS`] quadrature steps.
    pub fn invert<R: Reference + Clone>(
        &self,
        refs: Vec<R>,
        opts: &InversionOptions,
    ) -> Result<MimoInverse<R>, LinearError> {
        opts.validate()
            .map_err(|e| LinearError::Options(Box::new(e)))?;
        let m = self.m();
        if refs.len() != m {
            return Err(LinearError::ReferenceCount {
                given: refs.len(),
                expected: m,
            });
        }
        let nf = self.normal_form();
        for (i, reference) in refs.iter().enumerate() {
            let checked = match (self.dt(), reference.sample_time()) {
                (Some(dt), Some(given)) if (given - dt).abs() > 1e-9 * dt => Err(format!(
                    "a sequence sampled at dt = {given}, the plant at dt = {dt}"
                )),
                (Some(_), _) => Ok(()),
                (None, _) => check_reference(reference, nf.r[i]).map_err(|e| e.to_string()),
            };
            checked.map_err(|e| LinearError::Reference(format!("output {i}: {e}")))?;
        }
        let transition = refs
            .iter()
            .map(Reference::transition)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (t0, tf)| {
                (a.min(t0), b.max(tf))
            });
        let span = (transition.1 - transition.0).max(0.0);
        let shortest = refs
            .iter()
            .map(|r| {
                let (a, b) = r.transition();
                b - a
            })
            .filter(|s| *s > 0.0)
            .fold(span, f64::min);
        let tol = opts.hyperbolicity_tol;
        let (modal, split, rates) = if let Some(dt) = self.dt() {
            let split = if nf.internal_dim() == 0 {
                None
            } else {
                Some(Split::discrete(&nf.q, tol).map_err(LinearError::Split)?)
            };
            // |z|^k = e^{k ln|z|}: the rates per second of the slowest modes.
            let rate = |pick: fn(f64) -> bool| {
                split.as_ref().and_then(|s| {
                    s.eigenvalues
                        .iter()
                        .map(|e| e.re.hypot(e.im))
                        .filter(|r| pick(*r))
                        .map(|r| r.ln().abs() / dt)
                        .reduce(f64::min)
                })
            };
            let rates = (rate(|r| r < 1.0), rate(|r| r > 1.0));
            (None, split, rates)
        } else {
            let modal = Modal::new(&nf.q, tol)?;
            modal
                .check_steps(span, shortest)
                .map_err(|steps| LinearError::TooManySamples {
                    samples: steps,
                    max: MAX_STEPS as u64,
                })?;
            let rates = modal.slowest;
            (Some(modal), None, rates)
        };
        let window = match opts.window {
            Some(w) => w,
            None => {
                let pad = |rate: Option<f64>| match (opts.padding, rate) {
                    (Some(p), _) => p,
                    (None, Some(rate)) => ((1.0 / opts.tail_tol).ln() / rate).min(opts.max_padding),
                    (None, None) => 0.0,
                };
                // The unstable modes' tail is before the transition, the stable ones' after;
                // in discrete time u[k] reads y[k + r_i]: the inputs start r_max samples
                // before the outputs move.
                let margin = 0.01 * span.max(1e-300);
                let lead = self.dt().map_or(0.0, |dt| {
                    dt * nf.r.iter().max().copied().unwrap_or(0) as f64
                });
                [
                    transition.0 - lead - pad(rates.1).max(margin),
                    transition.1 + pad(rates.0).max(margin),
                ]
            }
        };
        Ok(MimoInverse {
            plant: self.clone(),
            refs,
            transition,
            shortest,
            window,
            modal,
            split,
            check_dt: opts.check_dt,
        })
    }
}

impl<R: Reference> MimoInverse<R> {
    /// The plant.
    pub fn plant(&self) -> &MimoPlant {
        &self.plant
    }

    /// The references, one per output.
    pub fn references(&self) -> &[R] {
        &self.refs
    }

    /// Where results are shown by default: the transitions padded until the tails have decayed
    /// to `tail_tol` (or the window of the options).
    pub fn window(&self) -> [f64; 2] {
        self.window
    }

    /// The union `(min t0_i, max tf_i)` of the references' transitions.
    pub fn transition(&self) -> (f64, f64) {
        self.transition
    }

    /// The inverse on the grid `a, a + dt, ..` rounded to `dt` ([`round_grid`]) over the
    /// window (continuous), or at the samples `k dt` in the window (discrete; `dt` must be the
    /// plant's).
    ///
    /// # Errors
    /// [`LinearError::InvalidOption`] for a bad `dt`; as [`MimoInverse::sample_at`].
    pub fn sample(&self, dt: f64) -> Result<MimoSamples, LinearError> {
        self.sample_range(dt, self.window)
    }

    /// [`MimoInverse::sample`] over `[a, b]`.
    ///
    /// # Errors
    /// As [`MimoInverse::sample`].
    pub fn sample_range(&self, dt: f64, [a, b]: [f64; 2]) -> Result<MimoSamples, LinearError> {
        let bad = |reason: &'static str| LinearError::InvalidOption {
            name: "dt",
            value: dt,
            reason,
        };
        if !(dt.is_finite() && dt > 0.0) {
            return Err(bad("must be finite and positive"));
        }
        let times = if let Some(plant_dt) = self.plant.dt() {
            if (dt - plant_dt).abs() > 1e-9 * plant_dt {
                return Err(bad("a discrete plant is sampled at its own dt"));
            }
            let (k0, k1) = ((a / dt).ceil(), (b / dt).floor());
            let count = k1 - k0 + 1.0;
            if !(count.is_finite() && count <= MAX_SAMPLES as f64) {
                return Err(LinearError::TooManySamples {
                    samples: if count.is_finite() {
                        count as u64
                    } else {
                        u64::MAX
                    },
                    max: MAX_SAMPLES as u64,
                });
            }
            (0..count.max(0.0) as u64)
                .map(|k| (k0 + k as f64) * dt)
                .collect()
        } else {
            round_grid(a, b, dt).map_err(|e| LinearError::Options(Box::new(e)))?
        };
        self.sample_at(&times)
    }

    /// The inverse at the times `t` (sorted or not; a discrete plant's at the samples
    /// `round(t / dt)`).
    ///
    /// # Errors
    /// [`LinearError::InvalidOption`] for a non-finite time; [`LinearError::TooManySamples`]
    /// beyond [`MAX_SAMPLES`].
    pub fn sample_at(&self, t: &[f64]) -> Result<MimoSamples, LinearError> {
        if t.len() > MAX_SAMPLES {
            return Err(LinearError::TooManySamples {
                samples: t.len() as u64,
                max: MAX_SAMPLES as u64,
            });
        }
        if let Some(v) = t.iter().find(|v| !v.is_finite()) {
            return Err(LinearError::InvalidOption {
                name: "t",
                value: *v,
                reason: "sample times must be finite",
            });
        }
        // |t| up to 1e15 s (and |t / dt| below 4e15 samples): beyond, the times' own
        // round-off exceeds any step and sample indices leave the exact integers.
        let limit = self.plant.dt().map_or(1e15, |dt| (4e15 * dt).min(1e15));
        if let Some(v) = t.iter().find(|v| v.abs() > limit) {
            return Err(LinearError::InvalidOption {
                name: "t",
                value: *v,
                reason: "sample times beyond 1e15 s (or 4e15 samples) are not resolved",
            });
        }
        match self.plant.dt() {
            Some(dt) => self.discrete_at(t, dt),
            None => Ok(self.continuous_at(t)),
        }
    }

    /// The largest `|u_i|` of each input on the grid of `check_dt` (the plant's `dt` for a
    /// discrete plant) over the transitions with 1 % margins, as the SISO inverse of a linear
    /// plant reports it (outside, the tails decay from their values at the transitions' ends).
    ///
    /// # Errors
    /// As [`MimoInverse::sample`].
    pub fn u_max(&self) -> Result<Vec<f64>, LinearError> {
        let dt = self.plant.dt().unwrap_or(self.check_dt);
        let (t0, tf) = self.transition;
        let margin = 0.01 * (tf - t0).max(0.0);
        let s = self.sample_range(dt, [t0 - margin, tf + margin])?;
        Ok((0..s.u.ncols()).map(|j| s.u.column(j).amax()).collect())
    }

    /// `xi` and `y^(r)` of every output at `t` (continuous).
    fn jets(&self, t: f64) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
        let nf = self.plant.normal_form();
        let m = nf.m();
        let mut xi = DVector::zeros(nf.xi_dim());
        let mut top = DVector::zeros(m);
        let mut y = DVector::zeros(m);
        for (i, reference) in self.refs.iter().enumerate() {
            let ri = nf.r[i];
            let jet = reference.jet(t, ri);
            for k in 0..ri {
                xi[nf.offsets[i] + k] = jet.d(k);
            }
            top[i] = jet.d(ri);
            y[i] = jet.d(0);
        }
        (xi, top, y)
    }

    /// The forcing of `eta` with every output at rest (before or after the transitions).
    fn rest_forcing(&self, after: bool, discrete: bool) -> DVector<f64> {
        let nf = self.plant.normal_form();
        let c: Vec<f64> = self
            .refs
            .iter()
            .map(|r| if after { r.rest().1 } else { r.rest().0 })
            .collect();
        let (xi, top) = nf.rest(&c, discrete);
        nf.forcing(&xi, &top)
    }

    /// The closed-form solution ([`Polynomial`]) when every reference is a polynomial of
    /// known degree on each piece of its transition (constant outside it) and the particular
    /// solution is well conditioned; `None` otherwise (the quadrature then solves it).
    fn closed_form(&self, modal: &Modal) -> Option<Polynomial> {
        let nf = self.plant.normal_form();
        let (t0, tf) = self.transition;
        if tf <= t0 {
            return None;
        }
        let mut degree = 0;
        let mut edges = vec![t0, tf];
        for reference in &self.refs {
            let d = reference.polynomial_degree()?;
            degree = degree.max(d);
            let (a, b) = reference.transition();
            edges.extend([a, b]);
            edges.extend(reference.breakpoints(d));
        }
        if nf.r.iter().any(|r| r + degree > crate::system::MAX_ORDER) {
            return None;
        }
        edges.retain(|e| *e >= t0 && *e <= tf);
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        let nxi = nf.xi_dim();
        let m = nf.m();
        // The forcing is [R | b] times (xi, y^(r)): xi in its offsets, the tops after it.
        let input = DMatrix::from_fn(nf.r_xi.nrows(), nxi + m, |i, k| {
            if k < nxi {
                nf.r_xi[(i, k)]
            } else {
                nf.b_top[(i, k - nxi)]
            }
        });
        let derivs = |t: f64, out: &mut [DVector<f64>]| {
            for (i, reference) in self.refs.iter().enumerate() {
                let ri = nf.r[i];
                let jet = reference.jet(t, ri + out.len() - 1);
                for (k, o) in out.iter_mut().enumerate() {
                    for j in 0..ri {
                        o[nf.offsets[i] + j] = jet.d(k + j);
                    }
                    o[nxi + i] = jet.d(k + ri);
                }
            }
        };
        let rest = |after: bool| {
            let c: Vec<f64> = self
                .refs
                .iter()
                .map(|r| if after { r.rest().1 } else { r.rest().0 })
                .collect();
            let (xi, top) = nf.rest(&c, false);
            let mut p = DVector::zeros(nxi + m);
            p.rows_mut(0, nxi).copy_from(&xi);
            p.rows_mut(nxi, m).copy_from(&top);
            p
        };
        let nz = modal.ls.nrows() + modal.lu.nrows();
        Polynomial::new(
            modal,
            &input,
            edges,
            degree,
            &derivs,
            &rest(false),
            &rest(true),
            DVector::zeros(nz),
        )
    }

    fn continuous_at(&self, t: &[f64]) -> MimoSamples {
        let nf = self.plant.normal_form();
        let (t0, tf) = self.transition;
        let mut out = MimoSamples::with_capacity(t.len(), nf, self.plant.n());
        let Some(modal) = self.modal.as_ref() else {
            return out;
        };
        if let Some(exact) = self.closed_form(modal) {
            let (ns, nu) = (modal.ls.nrows(), modal.lu.nrows());
            let mut z = DVector::zeros(ns + nu);
            let mut hint = 0;
            for &s in t {
                exact.at(s, &mut hint, &mut z);
                let eta = &modal.cols_s * z.rows(0, ns) + &modal.cols_u * z.rows(ns, nu);
                let (xi, top, y) = self.jets(s);
                let u = nf.input(&xi, &eta, &top);
                let x = nf.state(&xi, &eta);
                out.push(s, &u, &y, &x, &eta);
            }
            return out;
        }
        let mut nodes: Vec<f64> = t.to_vec();
        nodes.extend([t0, tf]);
        for reference in &self.refs {
            // Each reference's own transition: its ends are where its forcing has kinks.
            let (a, b) = reference.transition();
            nodes.extend([a, b]);
            nodes.extend(
                reference
                    .breakpoints(nf.r.iter().max().copied().unwrap_or(0) + 2)
                    .into_iter()
                    .filter(|b| *b > t0 && *b < tf),
            );
        }
        nodes.sort_by(f64::total_cmp);
        nodes.dedup();
        let nodes = modal.refine(&nodes, t0, tf, self.shortest);
        let forcing = |s: f64, f: &mut DVector<f64>| {
            // f = R xi + b y^(r), column by column, without allocating.
            f.fill(0.0);
            for (i, reference) in self.refs.iter().enumerate() {
                let ri = nf.r[i];
                let jet = reference.jet(s, ri);
                for k in 0..ri {
                    f.axpy(jet.d(k), &nf.r_xi.column(nf.offsets[i] + k), 1.0);
                }
                f.axpy(jet.d(ri), &nf.b_top.column(i), 1.0);
            }
        };
        let (zs, zu) = modal.sweeps(
            &nodes,
            &forcing,
            &self.rest_forcing(false, false),
            &self.rest_forcing(true, false),
            (t0, tf, self.shortest),
        );
        for &s in t {
            let i = nodes.partition_point(|n| *n < s);
            let eta = &modal.cols_s * &zs[i] + &modal.cols_u * &zu[i];
            let (xi, top, y) = self.jets(s);
            let u = nf.input(&xi, &eta, &top);
            let x = nf.state(&xi, &eta);
            out.push(s, &u, &y, &x, &eta);
        }
        out
    }

    fn discrete_at(&self, t: &[f64], dt: f64) -> Result<MimoSamples, LinearError> {
        let nf = self.plant.normal_form();
        let mut out = MimoSamples::with_capacity(t.len(), nf, self.plant.n());
        let ks: Vec<i64> = t.iter().map(|v| (v / dt).round() as i64).collect();
        let (Some(&kmin), Some(&kmax)) = (ks.iter().min(), ks.iter().max()) else {
            return Ok(out);
        };
        // The references move on samples k0 ..= k1; the recursions run over [lo, hi].
        let (t0, tf) = self.transition;
        // The forcing at k reads y[k ..= k + r_i]: rest before k0, whatever r_i.
        let rmax = nf.r.iter().max().copied().unwrap_or(0) as i64;
        let k0 = (t0 / dt).floor() as i64 - 1 - rmax;
        let k1 = (tf / dt).ceil() as i64 + 1;
        let lo = kmin.min(k0);
        let hi = kmax.max(k1);
        let span = (hi - lo) as u64 + 1;
        if span > MAX_SAMPLES as u64 {
            return Err(LinearError::TooManySamples {
                samples: span,
                max: MAX_SAMPLES as u64,
            });
        }
        let y_at = |i: usize, k: i64| self.refs[i].y(k as f64 * dt);
        let sample = |k: i64| {
            let mut xi = DVector::zeros(nf.xi_dim());
            let mut top = DVector::zeros(nf.m());
            for (i, &ri) in nf.r.iter().enumerate() {
                for j in 0..ri {
                    xi[nf.offsets[i] + j] = y_at(i, k + j as i64);
                }
                top[i] = y_at(i, k + ri as i64);
            }
            (xi, top)
        };
        let nw = nf.internal_dim();
        let n_s = self.split.as_ref().map_or(0, |s| s.n_stable);
        let (ls, lu, ts, tu, cs, cu) = match self.split.as_ref() {
            Some(s) => (
                s.stable_block(),
                s.unstable_block(),
                s.stable_rows(),
                s.unstable_rows(),
                s.stable_columns(),
                s.unstable_columns(),
            ),
            None => {
                let e = DMatrix::zeros(0, 0);
                (e.clone(), e.clone(), e.clone(), e.clone(), e.clone(), e)
            }
        };
        let n_u = nw - n_s;
        let rest = |l: &DMatrix<f64>, rows: &DMatrix<f64>, f: &DVector<f64>| {
            let k = l.nrows();
            if k == 0 {
                return Ok(DVector::zeros(0));
            }
            (DMatrix::identity(k, k) - l)
                .lu()
                .solve(&(rows * f))
                .ok_or(LinearError::ZeroAtRest { discrete: true })
        };
        let (f0, f1) = (
            self.rest_forcing(false, true),
            self.rest_forcing(true, true),
        );
        let lu_inv = if n_u > 0 {
            lu.clone()
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: true })?
        } else {
            lu.clone()
        };
        let len = span as usize;
        let forcing: Vec<DVector<f64>> = (0..len)
            .map(|j| {
                let (xi, top) = sample(lo + j as i64);
                nf.forcing(&xi, &top)
            })
            .collect();
        // Stable: z[k+1] = L z[k] + F[k], from rest before lo (the references rest before k0,
        // so before lo <= k0 the rest value is exact).
        let mut zs = Vec::with_capacity(len);
        let mut z = rest(&ls, &ts, &f0)?;
        for f in &forcing {
            zs.push(z.clone());
            z = &ls * &z + &ts * f;
        }
        // Unstable: z[k] = L^-1 (z[k+1] - F[k]), from rest after hi.
        let mut zu = vec![DVector::zeros(n_u); len];
        let mut z = rest(&lu, &tu, &f1)?;
        for j in (0..len).rev() {
            z = &lu_inv * (&z - &tu * &forcing[j]);
            zu[j] = z.clone();
        }
        for &k in &ks {
            let j = (k - lo) as usize;
            let eta = &cs * &zs[j] + &cu * &zu[j];
            let (xi, top) = sample(k);
            let u = nf.input(&xi, &eta, &top);
            let x = nf.state(&xi, &eta);
            let y = DVector::from_fn(nf.m(), |i, _| y_at(i, k));
            out.push(k as f64 * dt, &u, &y, &x, &eta);
        }
        Ok(out)
    }
}
