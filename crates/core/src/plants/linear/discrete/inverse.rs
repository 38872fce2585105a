//! The bounded inverse as a sequence over every integer `k`: stored on the computed range,
//! along the exact tails outside it.

use nalgebra::DVector;

use super::plant::DiscretePlant;
use super::recursion::{power_times, Modes};
use super::{sample_count, MAX_SAMPLES};
use crate::plants::linear::LinearError;
use crate::reference::Reference;

/// The bounded inverse of a [`DiscretePlant`]: `u[k]` and `x[k]` for every integer `k`.
#[derive(Debug, Clone)]
pub struct DiscreteInverse<R> {
    pub(super) plant: DiscretePlant,
    /// The reference.
    pub reference: R,
    pub(super) ka: i64,
    pub(super) kb: i64,
    pub(super) y: Vec<f64>,
    pub(super) zs: Vec<f64>,
    pub(super) zu: Vec<f64>,
    /// `u[k]` on `[ka, kb]`.
    pub(super) u: Vec<f64>,
    pub(super) z0: DVector<f64>,
    pub(super) z1: DVector<f64>,
    pub(super) modes: Modes,
    pub(super) rest: (f64, f64),
    pub(super) range: [i64; 2],
}

/// Samples of a discrete inverse in bulk (see [`DiscreteInverse::sample`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DiscreteSamples {
    /// Sample indices.
    pub k: Vec<i64>,
    /// `k dt`.
    pub t: Vec<f64>,
    /// `y_d(k dt)`.
    pub y: Vec<f64>,
    /// `u_d[k]`.
    pub u: Vec<f64>,
    /// Plant states, row by row (`n` per sample).
    pub x: Vec<f64>,
    /// Internal states, row by row (`n - d` per sample).
    pub eta: Vec<f64>,
}

/// The desired state and input at one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretePoint {
    /// The sample index.
    pub k: i64,
    /// `t = k dt`.
    pub t: f64,
    /// `y_d(k dt)`.
    pub y: f64,
    /// The internal state `eta[k]`.
    pub eta: DVector<f64>,
    /// The plant state `x[k]`.
    pub x: DVector<f64>,
    /// The input `u[k]`.
    pub u: f64,
}

impl<R: Reference> DiscreteInverse<R> {
    /// The plant.
    pub fn plant(&self) -> &DiscretePlant {
        &self.plant
    }

    /// The samples where the recursions ran, `[ka, kb]` (exact tails outside).
    pub fn computed(&self) -> [i64; 2] {
        [self.ka, self.kb]
    }

    /// `u[k]` for `k` in [`computed`](Self::computed) (no copy).
    pub fn computed_inputs(&self) -> &[f64] {
        &self.u
    }

    /// The default output range `[k_first, k_last]`: the computed range extended until the
    /// tails have decayed to `tail_tol`.
    pub fn range(&self) -> [i64; 2] {
        self.range
    }

    /// `y_d(k dt)`.
    pub fn y(&self, k: i64) -> f64 {
        if k < self.ka {
            self.rest.0
        } else if let Some(v) = self.y.get((k - self.ka) as usize) {
            *v
        } else {
            self.rest.1
        }
    }

    /// The modal coordinates `(z_s, z_u)` at sample `k` (exact tails outside `[ka, kb]`).
    fn z(&self, k: i64) -> DVector<f64> {
        let ns = self.modes.ns;
        let m = self.z0.len();
        let nu = m - ns;
        let mut z = DVector::zeros(m);
        let kc = k.clamp(self.ka, self.kb);
        let j = (kc - self.ka) as usize;
        for i in 0..ns {
            z[i] = self.zs[j * ns + i];
        }
        for i in 0..nu {
            z[ns + i] = self.zu[j * nu + i];
        }
        if k < self.ka && nu > 0 {
            // z_u[k] = z_u* + L_u^{-(ka - k)} (z_u[ka] - z_u*).
            let dev = DVector::from_fn(nu, |i, _| z[ns + i] - self.z0[ns + i]);
            let dev = power_times(&self.modes.lu_inv, self.ka.abs_diff(k), dev);
            for i in 0..nu {
                z[ns + i] = self.z0[ns + i] + dev[i];
            }
        } else if k > self.kb && ns > 0 {
            let dev = DVector::from_fn(ns, |i, _| z[i] - self.z1[i]);
            let dev = power_times(&self.modes.ls, k.abs_diff(self.kb), dev);
            for i in 0..ns {
                z[i] = self.z1[i] + dev[i];
            }
        }
        z
    }

    /// The desired state and input at sample `k` (any `k`).
    pub fn at(&self, k: i64) -> DiscretePoint {
        let nf = &self.plant.nf;
        let d = nf.r;
        let eta = &self.modes.t * self.z(k);
        let w: Vec<f64> = (0..=d as i64)
            .map(|j| self.y(k.saturating_add(j)))
            .collect();
        DiscretePoint {
            k,
            t: k as f64 * self.plant.dt,
            y: self.y(k),
            x: nf.state(&w[..d], eta.as_slice()),
            u: nf.input_from_samples(&w, eta.as_slice()),
            eta,
        }
    }

    /// The deviations `z_u[k] - z_u*` of the unstable tail for `k = first..=end` (`end < ka`),
    /// flat and in order, computed backward from `ka` by `L_u^{-1}`.
    fn before_tail(&self, first: i64, end: i64) -> Vec<f64> {
        let ns = self.modes.ns;
        let nu = self.z0.len() - ns;
        let count = (end - first + 1).max(0) as usize;
        let mut out = vec![0.0; count * nu];
        if nu == 0 || count == 0 {
            return out;
        }
        // The deviation at `end` from ka, then one L_u^{-1} per sample down to `first`.
        let zk = self.z(end);
        let mut dev = DVector::from_fn(nu, |i, _| zk[ns + i] - self.z0[ns + i]);
        for i in (0..count).rev() {
            out[i * nu..(i + 1) * nu].copy_from_slice(dev.as_slice());
            dev = &self.modes.lu_inv * dev;
        }
        out
    }

    /// Call `f(k, z)` with the modal coordinates at every `k` in `[first, last]`, in order:
    /// stored inside the computed range, along the exact tails (one matrix-vector product per
    /// sample) outside it.
    fn for_each_z(&self, first: i64, last: i64, mut f: impl FnMut(i64, &[f64])) {
        let ns = self.modes.ns;
        let m = self.z0.len();
        let nu = m - ns;
        let mut z = DVector::zeros(m);
        let mut k = first;
        // Before: the unstable tail, computed backward from ka by L_u^{-1} (contracting; a
        // forward pass by L_u would amplify round-off in the faster modes) and then visited
        // in order.
        if k < self.ka && k <= last {
            let end = last.min(self.ka - 1);
            let devs = self.before_tail(k, end);
            z.as_mut_slice()[..ns].copy_from_slice(&self.z0.as_slice()[..ns]);
            for (i, kk) in (k..=end).enumerate() {
                // (No unstable modes: the rest state itself, every sample.)
                for l in 0..nu {
                    z[ns + l] = self.z0[ns + l] + devs[i * nu + l];
                }
                f(kk, z.as_slice());
            }
            k = end + 1;
        }
        while k <= last.min(self.kb) {
            let j = (k - self.ka) as usize;
            z.as_mut_slice()[..ns].copy_from_slice(&self.zs[j * ns..(j + 1) * ns]);
            z.as_mut_slice()[ns..].copy_from_slice(&self.zu[j * nu..(j + 1) * nu]);
            f(k, z.as_slice());
            k += 1;
        }
        if k <= last {
            z = self.z(k);
            while k <= last {
                f(k, z.as_slice());
                let dev = z.rows(0, ns) - self.z1.rows(0, ns);
                let next = &self.modes.ls * dev;
                for i in 0..ns {
                    z[i] = self.z1[i] + next[i];
                }
                k += 1;
            }
        }
    }

    /// The samples `k = first..=last` in bulk: `t`, `y_d`, `u_d` and, row by row, the plant
    /// states `x` (`n` per sample) and the internal states `eta` (`n - d` per sample).
    ///
    /// # Errors
    /// [`LinearError::TooManySamples`].
    pub fn sample(&self, first: i64, last: i64) -> Result<DiscreteSamples, LinearError> {
        let u = self.inputs(first, last)?;
        let nf = &self.plant.nf;
        let (n, m, d) = (nf.t.nrows(), nf.m(), nf.r);
        let count = u.len();
        let mut out = DiscreteSamples {
            k: Vec::with_capacity(count),
            t: Vec::with_capacity(count),
            y: Vec::with_capacity(count),
            u,
            x: Vec::with_capacity(count * n),
            eta: Vec::with_capacity(count * m),
        };
        let mut full = vec![0.0; n];
        let dt = self.plant.dt;
        self.for_each_z(first, last, |k, z| {
            out.k.push(k);
            out.t.push(k as f64 * dt);
            out.y.push(self.y(k));
            for (i, slot) in full.iter_mut().enumerate().take(d) {
                *slot = self.y(k.saturating_add(i as i64));
            }
            for i in 0..m {
                let mut acc = 0.0;
                for (l, zl) in z.iter().enumerate() {
                    acc += self.modes.t[(i, l)] * zl;
                }
                full[d + i] = acc;
                out.eta.push(acc);
            }
            for i in 0..n {
                let mut acc = 0.0;
                for (l, v) in full.iter().enumerate() {
                    acc += nf.t_inv[(i, l)] * v;
                }
                out.x.push(acc);
            }
        });
        Ok(out)
    }

    /// The inputs `u[k]` for `k` in `[first, last]`, fast: stored inside the computed range,
    /// along the tails (one matrix-vector product per sample) outside it.
    ///
    /// # Errors
    /// [`LinearError::TooManySamples`].
    pub fn inputs(&self, first: i64, last: i64) -> Result<Vec<f64>, LinearError> {
        let count = sample_count(first, last)?;
        if count > MAX_SAMPLES {
            return Err(LinearError::TooManySamples {
                samples: count,
                max: MAX_SAMPLES,
            });
        }
        let mut out = Vec::with_capacity(count as usize);
        // Before the computed range: the unstable tail (computed backward, see for_each_z).
        let before_end = last.min(self.ka - 1);
        if first <= before_end {
            self.for_each_z(first, before_end, |k, z| out.push(self.input_at(k, z)));
        }
        // Inside: stored.
        let (lo, hi) = (first.max(self.ka), last.min(self.kb));
        if lo <= hi {
            out.extend_from_slice(&self.u[(lo - self.ka) as usize..=(hi - self.ka) as usize]);
        }
        // After: the stable tail.
        let after_start = first.max(self.kb + 1);
        if after_start <= last {
            self.for_each_z(after_start, last, |k, z| out.push(self.input_at(k, z)));
        }
        Ok(out)
    }

    /// `u[k]` from the modal coordinates `z` at sample `k`.
    fn input_at(&self, k: i64, z: &[f64]) -> f64 {
        let nf = &self.plant.nf;
        let d = nf.r;
        let eta = &self.modes.t * DVector::from_column_slice(z);
        let w: Vec<f64> = (0..=d as i64)
            .map(|j| self.y(k.saturating_add(j)))
            .collect();
        nf.input_from_samples(&w, eta.as_slice())
    }
}
