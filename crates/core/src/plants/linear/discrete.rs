//! Discrete-time linear plants: the bounded inverse by forward and backward recursion, the
//! practitioners' baselines (ZPETC, ZMETC, NPZ-ignore, the causal inverse) and the plant's
//! response to any input sequence.
//!
//! With delay `d` the normal form ([`LinearNormalForm`]) reads, on the samples `y[k] = y_d(k dt)`,
//!
//! ```text
//! eta[k+1] = Q eta[k] + R (y[k], .., y[k+d-1]) + b y[k+d],    u[k] = (y[k+d] - C A^d x[k]) / g
//! ```
//!
//! Split `Q` at the unit circle, `eta = T_s z_s + T_u z_u`: the stable modes are recursed
//! forward from the rest before the move, the unstable ones backward from the rest after it.
//! Both boundary values are exact (the reference rests there), so the inverse sequence gives
//! `y[k] = y_d(k dt)` for every `k` to round-off, and outside the computed range the modes
//! follow their exact tails (`z_u[k] = z_u* + L_u^(k - ka) (z_u[ka] - z_u*)` before it, the
//! stable part after it).

use nalgebra::{DMatrix, DVector, Dyn};
use serde::Serialize;

use super::normal_form::LinearNormalForm;
use super::{poly, rest_state, LinearError, StateSpace};
use crate::linalg::split::Eigenvalue;
use crate::linalg::Split;
use crate::reference::Reference;

/// The most samples one inverse or baseline computes (1e7, as the continuous grids).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// A discrete-time SISO plant `x[k+1] = A x[k] + B u[k]`, `y[k] = C x[k] + D u[k]`, sample
/// time `dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretePlant {
    ss: StateSpace,
    dt: f64,
    nf: LinearNormalForm,
}

/// Options of [`DiscretePlant::invert`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiscreteOptions {
    /// The default output range extends until the tails have decayed to this fraction
    /// (default `1e-12`).
    pub tail_tol: f64,
    /// Zeros with `||z| - 1| <= hyperbolicity_tol` are refused (default `1e-8`).
    pub hyperbolicity_tol: f64,
    /// The longest automatic pre-actuation or settling range, in samples (default 100000).
    pub max_tail_samples: u64,
}

impl Default for DiscreteOptions {
    fn default() -> Self {
        Self {
            tail_tol: 1e-12,
            hyperbolicity_tol: 1e-8,
            max_tail_samples: 100_000,
        }
    }
}

impl DiscreteOptions {
    /// Check the options, naming the bad one.
    ///
    /// # Errors
    /// [`LinearError::InvalidOption`].
    pub fn validate(&self) -> Result<(), LinearError> {
        let bad = |name, value, reason| {
            Err(LinearError::InvalidOption {
                name,
                value,
                reason,
            })
        };
        if !(self.tail_tol.is_finite() && self.tail_tol > 0.0 && self.tail_tol < 1.0) {
            return bad("tail_tol", self.tail_tol, "must be in (0, 1)");
        }
        if !(self.hyperbolicity_tol.is_finite() && (0.0..1.0).contains(&self.hyperbolicity_tol)) {
            return bad(
                "hyperbolicity_tol",
                self.hyperbolicity_tol,
                "must be in [0, 1)",
            );
        }
        if self.max_tail_samples > MAX_SAMPLES / 2 {
            return bad(
                "max_tail_samples",
                self.max_tail_samples as f64,
                "must be at most 5e6",
            );
        }
        Ok(())
    }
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
        let nf = LinearNormalForm::new(&ss)?;
        Ok(Self { ss, dt, nf })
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
    /// [`LinearError::PoleAtRest`] for a pole at `z = 1`.
    pub fn dc_gain(&self) -> Result<f64, LinearError> {
        let n = self.ss.n();
        let x = (DMatrix::identity(n, n) - self.ss.a())
            .lu()
            .solve(self.ss.b())
            .ok_or(LinearError::PoleAtRest { discrete: true })?;
        Ok(self.ss.d() + self.ss.c().dot(&x))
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
        opts.validate()?;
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
        let nu = m - ns;
        let len = (kb - ka + 1) as usize;
        let z0 = modes.to_modal(&eta0);
        let z1 = modes.to_modal(&eta1);
        // Modal forcing at sample j (index into y): F (y[j], .., y[j + d]) with
        // F = T^{-1} [R | b] (m x (d + 1)), stored row-major.
        let mut rb = DMatrix::<f64>::zeros(m, d + 1);
        for i in 0..m {
            for k in 0..d {
                rb[(i, k)] = self.nf.r_xi[(i, k)];
            }
            rb[(i, d)] = self.nf.b_top[i];
        }
        let fm = &modes.t_inv * rb;
        let f_rows: Vec<f64> = (0..m)
            .flat_map(|i| (0..=d).map(move |k| (i, k)))
            .map(|(i, k)| fm[(i, k)])
            .collect();
        let ls = row_major(&modes.ls);
        let lu_inv = row_major(&modes.lu_inv);
        // The inputs: u = y[j + d] / g + u_xi . xi + (T^T u_eta) . z.
        let ut = modes.t.tr_mul(&self.nf.u_eta);
        let inv_g = 1.0 / self.nf.g;
        let (ut_s, ut_u) = ut.as_slice().split_at(ns);
        let coef = InputCoefficients {
            inv_g,
            u_xi: self.nf.u_xi.as_slice(),
            ut_s,
            ut_u,
        };
        let fused = Fused {
            y: &y,
            len,
            f_rows: &f_rows,
            ls: &ls,
            lu_inv: &lu_inv,
            z0_s: &z0.as_slice()[..ns],
            z1_u: &z1.as_slice()[ns..],
            coef: &coef,
        };
        let fast = match (d + 1, ns, nu) {
            (2, 1, 1) => Some(fused.run::<2, 1, 1>()),
            (2, 0, 1) => Some(fused.run::<2, 0, 1>()),
            (2, 1, 0) => Some(fused.run::<2, 1, 0>()),
            (3, 1, 1) => Some(fused.run::<3, 1, 1>()),
            (2, 2, 1) => Some(fused.run::<2, 2, 1>()),
            (2, 1, 2) => Some(fused.run::<2, 1, 2>()),
            (3, 0, 1) => Some(fused.run::<3, 0, 1>()),
            _ => None,
        };
        let (zs, zu, u) = if let Some(done) = fast {
            done
        } else {
            // The modal forcings first, in the slots the recursions will overwrite (independent
            // samples: this pass vectorises): g_s[j] in zs[j + 1], g_u[j] in zu[j].
            // Built by pushing in order (no zeroing pass): zs = (z0_s, g_s[0], g_s[1], ..),
            // zu = (g_u[0], g_u[1], .., z1_u).
            let mut zs = Vec::with_capacity(len * ns);
            let mut zu = Vec::with_capacity(len * nu);
            zs.extend_from_slice(&z0.as_slice()[..ns]);
            let (rows_s, rows_u) = f_rows.split_at(ns * (d + 1));
            forcing_pass(&y, len, d + 1, rows_s, rows_u, &mut zs, &mut zu);
            zu.extend_from_slice(&z1.as_slice()[ns..]);
            // Stable modes forward from the rest before the move: z[j+1] = L_s z[j] + g_s[j].
            if ns > 0 {
                forward(&mut zs, &ls, ns);
            }
            // Unstable modes backward from the rest after it: z[j] = L_u^{-1} (z[j+1] - g_u[j]).
            if nu > 0 {
                backward(&mut zu, &lu_inv, nu);
            }
            let u = coef.pass(&y, len, d + 1, ns, nu, &zs, &zu);
            (zs, zu, u)
        };
        // The automatic output range: until the tails decayed to tail_tol.
        let pad = |rate: Option<f64>| -> i64 {
            match rate {
                Some(r) if r > 0.0 && r < 1.0 => {
                    let n = (opts.tail_tol.ln() / r.ln()).ceil();
                    (n.max(0.0) as u64).min(opts.max_tail_samples) as i64
                }
                Some(_) => 1,
                None => 0,
            }
        };
        let slow_u = modes.unstable_radius.map(|r| 1.0 / r);
        let range = [
            ka - pad(slow_u),
            kb + pad(modes.stable_radius).max(d as i64),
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

/// The modal forcings `F_i . (y[j], .., y[j + d])` of every sample `j < len - 1` (`d1 = d + 1`),
/// the stable ones pushed onto `zs`, the unstable ones onto `zu`.
fn forcing_pass(
    y: &[f64],
    len: usize,
    d1: usize,
    rows_s: &[f64],
    rows_u: &[f64],
    zs: &mut Vec<f64>,
    zu: &mut Vec<f64>,
) {
    for window in y.windows(d1).take(len - 1) {
        for row in rows_s.chunks_exact(d1) {
            zs.push(row.iter().zip(window).map(|(a, b)| a * b).sum());
        }
        for row in rows_u.chunks_exact(d1) {
            zu.push(row.iter().zip(window).map(|(a, b)| a * b).sum());
        }
    }
}

/// The whole recursion in two passes for small sizes known at compile time: forward (the
/// forcings, the stable modes, the unstable forcings stored) and backward (the unstable modes
/// and the inputs). Same arithmetic as the general path's passes, in the same order per sample.
struct Fused<'a> {
    y: &'a [f64],
    len: usize,
    f_rows: &'a [f64],
    ls: &'a [f64],
    lu_inv: &'a [f64],
    z0_s: &'a [f64],
    z1_u: &'a [f64],
    coef: &'a InputCoefficients<'a>,
}

impl Fused<'_> {
    /// `(zs, zu, u)` on the computed range.
    #[allow(clippy::needless_range_loop)] // fixed-size index loops, unrolled
    fn run<const D1: usize, const NS: usize, const NU: usize>(
        &self,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let len = self.len;
        let y = self.y;
        let row = |i: usize| -> &[f64] { &self.f_rows[i * D1..(i + 1) * D1] };
        let mut zs = vec![0.0; len * NS];
        let mut zu = vec![0.0; len * NU];
        let mut u = vec![0.0; len];
        zs[..NS].copy_from_slice(self.z0_s);
        let mut cur = [0.0; NS];
        cur.copy_from_slice(self.z0_s);
        for j in 0..len - 1 {
            let w = &y[j..j + D1];
            let mut next = [0.0; NS];
            for i in 0..NS {
                let f = row(i);
                let mut acc = 0.0;
                for k in 0..D1 {
                    acc += f[k] * w[k];
                }
                for l in 0..NS {
                    acc += self.ls[i * NS + l] * cur[l];
                }
                next[i] = acc;
            }
            zs[(j + 1) * NS..(j + 2) * NS].copy_from_slice(&next);
            cur = next;
            for i in 0..NU {
                let f = row(NS + i);
                let mut acc = 0.0;
                for k in 0..D1 {
                    acc += f[k] * w[k];
                }
                zu[j * NU + i] = acc;
            }
        }
        let c = self.coef;
        let input = |j: usize, zs_j: &[f64], zu_j: &[f64]| {
            let w = &y[j..j + D1];
            let mut acc = w[D1 - 1] * c.inv_g;
            for k in 0..D1 - 1 {
                acc += c.u_xi[k] * w[k];
            }
            for i in 0..NS {
                acc += c.ut_s[i] * zs_j[i];
            }
            for i in 0..NU {
                acc += c.ut_u[i] * zu_j[i];
            }
            acc
        };
        let mut curu = [0.0; NU];
        curu.copy_from_slice(self.z1_u);
        zu[(len - 1) * NU..].copy_from_slice(self.z1_u);
        u[len - 1] = input(len - 1, &zs[(len - 1) * NS..], &curu);
        for j in (0..len - 1).rev() {
            let mut diff = [0.0; NU];
            for i in 0..NU {
                diff[i] = curu[i] - zu[j * NU + i];
            }
            for i in 0..NU {
                let mut acc = 0.0;
                for l in 0..NU {
                    acc += self.lu_inv[i * NU + l] * diff[l];
                }
                curu[i] = acc;
            }
            zu[j * NU..(j + 1) * NU].copy_from_slice(&curu);
            u[j] = input(j, &zs[j * NS..(j + 1) * NS], &curu);
        }
        (zs, zu, u)
    }
}

/// `u = y[j + d] / g + u_xi . (y[j], .., y[j + d - 1]) + ut_s . z_s[j] + ut_u . z_u[j]`.
struct InputCoefficients<'a> {
    inv_g: f64,
    u_xi: &'a [f64],
    ut_s: &'a [f64],
    ut_u: &'a [f64],
}

impl InputCoefficients<'_> {
    /// The inputs of every sample (`d1 = d + 1`, `ns` stable and `nu` unstable modes).
    #[allow(clippy::too_many_arguments)]
    fn pass(
        &self,
        y: &[f64],
        len: usize,
        d1: usize,
        ns: usize,
        nu: usize,
        zs: &[f64],
        zu: &[f64],
    ) -> Vec<f64> {
        y.windows(d1)
            .take(len)
            .enumerate()
            .map(|(j, w)| {
                let mut acc = w[d1 - 1] * self.inv_g;
                for (a, b) in self.u_xi.iter().zip(w) {
                    acc += a * b;
                }
                for (a, b) in self.ut_s.iter().zip(&zs[j * ns..(j + 1) * ns]) {
                    acc += a * b;
                }
                for (a, b) in self.ut_u.iter().zip(&zu[j * nu..(j + 1) * nu]) {
                    acc += a * b;
                }
                acc
            })
            .collect()
    }
}

/// `z[j+1] = L z[j] + g[j]` in place over `z` (blocks of `n`; `g[j]` is stored in block
/// `j + 1`, block 0 holds the start), `L` row-major `n x n`.
fn forward(z: &mut [f64], l: &[f64], n: usize) {
    let mut cur = z[..n].to_vec();
    let mut next = vec![0.0; n];
    for chunk in z.chunks_exact_mut(n).skip(1) {
        for (i, out) in next.iter_mut().enumerate() {
            let row = &l[i * n..(i + 1) * n];
            *out = row
                .iter()
                .zip(&cur)
                .fold(chunk[i], |acc, (a, b)| acc + a * b);
        }
        chunk.copy_from_slice(&next);
        std::mem::swap(&mut cur, &mut next);
    }
}

/// `z[j] = L^{-1} (z[j+1] - g[j])` in place over `z`, from the last block back (`g[j]` is
/// stored in block `j`, the last block holds the end), `L^{-1}` row-major `n x n`.
fn backward(z: &mut [f64], l_inv: &[f64], n: usize) {
    let len = z.len() / n;
    let mut cur = z[(len - 1) * n..].to_vec();
    let mut diff = vec![0.0; n];
    for chunk in z.chunks_exact_mut(n).rev().skip(1) {
        for (dv, (c, g)) in diff.iter_mut().zip(cur.iter().zip(chunk.iter())) {
            *dv = c - g;
        }
        for (i, out) in chunk.iter_mut().enumerate() {
            let row = &l_inv[i * n..(i + 1) * n];
            *out = row.iter().zip(&diff).map(|(a, b)| a * b).sum();
        }
        cur.copy_from_slice(chunk);
    }
}

/// `L^p v` by repeated squaring (`O(log p)` products; `L` contracting, so the powers decay
/// instead of overflowing).
fn power_times(l: &DMatrix<f64>, mut p: u64, mut v: DVector<f64>) -> DVector<f64> {
    let mut sq = l.clone();
    while p > 0 {
        if p & 1 == 1 {
            v = &sq * v;
        }
        p >>= 1;
        if p > 0 {
            sq = &sq * &sq;
        }
        if v.amax() == 0.0 {
            break;
        }
    }
    v
}

/// The entries of `m`, row by row.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect()
}

/// The number of samples in `[first, last]` (0 when empty), refusing ranges that overflow or
/// exceed [`MAX_SAMPLES`].
fn sample_count(first: i64, last: i64) -> Result<u64, LinearError> {
    if last < first {
        return Ok(0);
    }
    let count = last.abs_diff(first).saturating_add(1);
    if count > MAX_SAMPLES || first.checked_add(count as i64).is_none() {
        return Err(LinearError::TooManySamples {
            samples: count,
            max: MAX_SAMPLES,
        });
    }
    Ok(count)
}

/// The index `k` of a sample time, checked to be representable.
fn sample_index(v: f64, what: &'static str) -> Result<i64, LinearError> {
    if v.is_finite() && v.abs() < 4e15 {
        Ok(v as i64)
    } else {
        Err(LinearError::InvalidOption {
            name: what,
            value: v,
            reason: "the transition is too far from t = 0 for the sample time",
        })
    }
}

/// The modal coordinates of the zero dynamics: `eta = T z`, `z = (z_s, z_u)`.
#[derive(Debug, Clone, PartialEq)]
struct Modes {
    ns: usize,
    t: DMatrix<f64>,
    t_inv: DMatrix<f64>,
    ls: DMatrix<f64>,
    lu_inv: DMatrix<f64>,
    /// The largest `|z|` of the stable zeros.
    stable_radius: Option<f64>,
    /// The smallest `|z|` of the unstable zeros.
    unstable_radius: Option<f64>,
}

impl Modes {
    fn new(split: Option<&Split<Dyn>>, m: usize) -> Self {
        let Some(s) = split else {
            return Self {
                ns: 0,
                t: DMatrix::zeros(0, 0),
                t_inv: DMatrix::zeros(0, 0),
                ls: DMatrix::zeros(0, 0),
                lu_inv: DMatrix::zeros(0, 0),
                stable_radius: None,
                unstable_radius: None,
            };
        };
        let ns = s.n_stable;
        // |z| > 1 for every eigenvalue: the block is invertible.
        let lu_inv = s
            .unstable_block()
            .try_inverse()
            .unwrap_or_else(|| DMatrix::zeros(m - ns, m - ns));
        let radius = |e: &Eigenvalue| e.re.hypot(e.im);
        Self {
            ns,
            t: s.t.clone(),
            t_inv: s.t_inv.clone(),
            ls: s.stable_block(),
            lu_inv,
            stable_radius: s.eigenvalues[..ns].iter().map(radius).reduce(f64::max),
            unstable_radius: s.eigenvalues[ns..].iter().map(radius).reduce(f64::min),
        }
    }

    fn to_modal(&self, eta: &DVector<f64>) -> DVector<f64> {
        &self.t_inv * eta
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

/// The bounded inverse of a [`DiscretePlant`]: `u[k]` and `x[k]` for every integer `k`.
#[derive(Debug, Clone)]
pub struct DiscreteInverse<R> {
    plant: DiscretePlant,
    /// The reference.
    pub reference: R,
    ka: i64,
    kb: i64,
    y: Vec<f64>,
    zs: Vec<f64>,
    zu: Vec<f64>,
    /// `u[k]` on `[ka, kb]`.
    u: Vec<f64>,
    z0: DVector<f64>,
    z1: DVector<f64>,
    modes: Modes,
    rest: (f64, f64),
    range: [i64; 2],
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
        let xi: Vec<f64> = (0..d as i64).map(|j| self.y(k.saturating_add(j))).collect();
        let top = self.y(k.saturating_add(d as i64));
        DiscretePoint {
            k,
            t: k as f64 * self.plant.dt,
            y: self.y(k),
            x: nf.state(&xi, eta.as_slice()),
            u: nf.input(&xi, eta.as_slice(), top),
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
        let xi: Vec<f64> = (0..d as i64).map(|j| self.y(k.saturating_add(j))).collect();
        nf.input(&xi, eta.as_slice(), self.y(k.saturating_add(d as i64)))
    }

    /// The tracking of `u` (inputs for `k = first, first + 1, ..`) fed through the plant from
    /// the rest state at `y_d(first dt)`: the output and the largest and rms `|y - y_d|`.
    ///
    /// # Errors
    /// [`LinearError::ZeroAtRest`].
    pub fn track(
        &self,
        name: &str,
        first: i64,
        u: Vec<f64>,
    ) -> Result<BaselineResult, LinearError> {
        let x0 = self.plant.rest_state(self.y(first))?;
        let resp = self.plant.response(&x0, &u);
        let mut max = 0.0f64;
        let mut sum = 0.0;
        for (i, y) in resp.y.iter().enumerate() {
            let e = (y - self.y(first + i as i64)).abs();
            max = max.max(e);
            sum += e * e;
        }
        let n = resp.y.len().max(1) as f64;
        Ok(BaselineResult {
            name: name.to_string(),
            first,
            u_max: u.iter().fold(0.0f64, |a, v| a.max(v.abs())),
            u,
            y: resp.y,
            max_error: max,
            rms_error: (sum / n).sqrt(),
            diverged_at: None,
        })
    }

    /// A baseline's input over `[first, last]` fed through the plant (see [`Baseline`]).
    ///
    /// # Errors
    /// As [`DiscreteInverse::track`]; [`LinearError::Eigen`].
    pub fn baseline(
        &self,
        kind: Baseline,
        first: i64,
        last: i64,
    ) -> Result<BaselineResult, LinearError> {
        let (p, dn) = self.plant.baseline_filter(kind)?;
        let g = self.plant.nf.g;
        let deg_p = p.len() as i64 - 1;
        let deg_d = dn.len() as i64 - 1;
        let rest_u = self.y(first) * poly::eval(&p, 1.0) / (g * poly::eval(&dn, 1.0));
        let count = sample_count(first, last)? as usize;
        let mut u: Vec<f64> = Vec::with_capacity(count);
        // Diverged: the input left 100 times the larger static input of the two rests (or
        // 1e8 when both are zero).
        let static_u = match self.plant.dc_gain() {
            Ok(g) if g != 0.0 => self.rest.0.abs().max(self.rest.1.abs()) / g.abs(),
            _ => 0.0,
        };
        let limit = if static_u > 0.0 {
            100.0 * static_u
        } else {
            1e8
        };
        let mut diverged_at = None;
        for idx in 0..count {
            let j = first + idx as i64;
            // dn(z) u = p(z) y / g at output index j: sum_i dn_i u[j - i] = sum_i p_i y[j - deg_d + deg_p - i] / g.
            let mut rhs = 0.0;
            for (i, pi) in p.iter().enumerate() {
                rhs += pi * self.y(j - deg_d + deg_p - i as i64);
            }
            rhs /= g;
            for (i, di) in dn.iter().enumerate().skip(1) {
                let past = if idx >= i { u[idx - i] } else { rest_u };
                rhs -= di * past;
            }
            let v = rhs / dn[0];
            if !v.is_finite() || v.abs() > limit {
                diverged_at = Some(j as f64 * self.plant.dt);
                break;
            }
            u.push(v);
        }
        let mut result = self.track(kind.name(), first, u)?;
        result.diverged_at = diverged_at;
        Ok(result)
    }
}

crate::named_enum! {
    /// The feedforward baselines practitioners compare a discrete inverse with. Write
    /// `G = g A(z)^{-1} B_a(z) B_u(z)` with the stable zeros in `B_a` and the unstable ones in
    /// `B_u` (monic polynomials, `A` the poles'):
    pub enum Baseline: "baseline" {
        /// Tomizuka's zero-phase-error tracking controller (1987):
        /// `F = A(z) B_u(1/z) / (g B_a(z) B_u(1)^2)`, so that `G F = B_u(z) B_u(1/z) / B_u(1)^2`
        /// has zero phase and unit static gain but a gain error at higher frequencies.
        Zpetc = "zpetc",
        /// The zero-magnitude-error tracking controller: each unstable zero `(z - a)` is
        /// inverted as its reflection `(1 - a z)`, so that `G F` is all-pass (unit magnitude,
        /// a phase error).
        Zmetc = "zmetc",
        /// NPZ-ignore: the unstable zeros are replaced by their static gain,
        /// `F = A(z) / (g B_a(z) B_u(1) z^(m_u))` (gain and phase errors).
        NpzIgnore = "npz-ignore",
        /// The causal inverse `F = 1/G` recursed forward: unbounded for a zero outside the
        /// unit circle.
        Causal = "causal",
    }
}

/// A feedforward input and what it achieves through the plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineResult {
    /// `stable-inversion` or the baseline's name.
    pub name: String,
    /// The sample index of the first input.
    pub first: i64,
    /// The inputs (until divergence, for a diverging baseline).
    #[serde(skip)]
    pub u: Vec<f64>,
    /// The plant's output for them.
    #[serde(skip)]
    pub y: Vec<f64>,
    /// `max |u|`.
    pub u_max: f64,
    /// `max_k |y[k] - y_d(k dt)|`.
    pub max_error: f64,
    /// The rms of `y[k] - y_d(k dt)`.
    pub rms_error: f64,
    /// The time where the input exceeded 100 times the static input of the larger rest (the
    /// causal inverse of a non-minimum-phase plant); the errors are those up to there.
    pub diverged_at: Option<f64>,
}

impl DiscretePlant {
    /// The baseline's filter `F = p(z) / (g dn(z))` (polynomials highest power first).
    fn baseline_filter(&self, kind: Baseline) -> Result<(Vec<f64>, Vec<f64>), LinearError> {
        let poles = self.poles()?;
        let zeros = self.zeros()?;
        let (stable, unstable): (Vec<Eigenvalue>, Vec<Eigenvalue>) =
            zeros.into_iter().partition(|z| z.re.hypot(z.im) < 1.0);
        let a = poly::from_roots(&poles);
        let ba = poly::from_roots(&stable);
        let bu = poly::from_roots(&unstable);
        let bu1 = poly::eval(&bu, 1.0);
        let mut rev = bu.clone();
        rev.reverse();
        let mut z_mu = vec![0.0; unstable.len() + 1];
        z_mu[0] = 1.0;
        Ok(match kind {
            Baseline::Zpetc => (
                poly::mul(&a, &rev),
                poly::mul(&ba, &z_mu.iter().map(|v| v * bu1 * bu1).collect::<Vec<_>>()),
            ),
            Baseline::Zmetc => (a, poly::mul(&ba, &rev)),
            Baseline::NpzIgnore => (
                a,
                poly::mul(&ba, &z_mu.iter().map(|v| v * bu1).collect::<Vec<_>>()),
            ),
            Baseline::Causal => (a, poly::mul(&ba, &bu)),
        })
    }
}
