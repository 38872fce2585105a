//! The offline preview inverse of a continuous linear plant: `u(t)` from `y_d` on
//! `(-inf, t + T]` only, the reference held at `y_d(t + T)` beyond.

use nalgebra::{DMatrix, DVector};

use super::PreviewError;
use crate::linalg::split::{Split, DEFAULT_HYPERBOLICITY_TOL};
use crate::plants::linear::{LinearError, LinearNormalForm, LinearPlant};
use crate::reference::{check_reference, Reference};

/// Gauss-Legendre nodes on `[0, 1]` (8 points, exact for degree 15).
const NODES: [f64; 8] = [
    0.019_855_071_751_231_856,
    0.101_666_761_293_186_63,
    0.237_233_795_041_835_5,
    0.408_282_678_752_175_1,
    0.591_717_321_247_825,
    0.762_766_204_958_164_5,
    0.898_333_238_706_813_4,
    0.980_144_928_248_768_1,
];
/// Their weights (summing to 1).
const WEIGHTS: [f64; 8] = [
    0.050_614_268_145_188_13,
    0.111_190_517_226_687_24,
    0.156_853_322_938_943_64,
    0.181_341_891_689_180_98,
    0.181_341_891_689_180_98,
    0.156_853_322_938_943_64,
    0.111_190_517_226_687_24,
    0.050_614_268_145_188_13,
];
/// The most integration steps over the transition (a zero far from the origin over a long
/// transition needs `|s| (t_f - t_0)` of them).
pub const MAX_STEPS: usize = 2_000_000;
/// The most sample times.
pub const MAX_TIMES: usize = 1_000_000;

/// The input computed from a finite preview, beside the exact stable inverse's.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousPreview {
    /// The preview `T`, in seconds.
    pub preview: f64,
    /// The sample times.
    pub t: Vec<f64>,
    /// `u_T(t)`: from `y_d` on `(-inf, t + T]`, held at `y_d(t + T)` beyond.
    pub u: Vec<f64>,
    /// `u_d(t)` of the exact stable inverse (the whole future of `y_d`).
    pub u_exact: Vec<f64>,
}

impl ContinuousPreview {
    /// `max |u_T - u_d|` over the samples (what the preview costs).
    pub fn max_error(&self) -> f64 {
        self.u
            .iter()
            .zip(&self.u_exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }
}

/// The stable inverse of a continuous linear SISO plant computed with a preview of `preview`
/// seconds, at the times `t`: `u_T(t)` uses `y_d` on `(-inf, t + T]` only and holds it at
/// `y_d(t + T)` beyond (Zou & Devasia 1999).
///
/// In the modal coordinates of the zero dynamics, `z_s' = L_s z_s + F_s w` (stable, from rest
/// before the transition: causal, so the preview does not change it) and
/// `z_u' = L_u z_u + F_u w` (unstable, the exact inverse's `z_u` the bounded solution backward
/// from rest after the transition). Holding the reference at `t + T` replaces
/// `z_u(t + T)` by the rest value `z_u*(y_d(t + T))`, so
///
/// ```text
/// z_u,T(t) = z_u(t) - e^{-L_u T} (z_u(t + T) - z_u*(y_d(t + T)))
/// ```
///
/// and the error decays like `e^{-sigma T}`, `sigma` the smallest real part of the unstable
/// zeros. Both recursions are exponential integrators (the matrix exponential of each step and
/// 8-point Gauss-Legendre quadrature of the forcing, restarted at the reference's
/// breakpoints; exact outside the transition), each run in its stable direction.
///
/// ```
/// use stinv::plants::linear::LinearPlant;
/// use stinv::preview::continuous_preview;
/// use stinv::reference::RestToRest;
///
/// // (1 - s) / ((s + 1)(s + 2)(s + 3)): a zero at s = 1.
/// let g = LinearPlant::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0])?;
/// let y = RestToRest::septic(1.0, 2.0, 0.0, 1.0)?;
/// // t + T must cover the move for both previews: t from -8 to 2 s.
/// let t: Vec<f64> = (0..=1000).map(|k| -8.0 + 0.01 * f64::from(k)).collect();
/// let (p4, p8) = (continuous_preview(&g, &y, 4.0, &t)?, continuous_preview(&g, &y, 8.0, &t)?);
/// let ratio = p8.max_error() / p4.max_error();
/// assert!((ratio / (-4.0f64).exp() - 1.0).abs() < 0.05); // e^-4
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`PreviewError::InvalidDuration`] for a preview that is negative or not finite;
/// [`PreviewError::InvalidTime`] for a non-finite time; [`PreviewError::TooManyTimes`] for more
/// than [`MAX_TIMES`] of them;
/// [`PreviewError::Reference`] for a reference not smooth enough for the relative degree;
/// [`PreviewError::Plant`] for a zero on (or near) the imaginary axis; [`PreviewError::TooStiff`]
/// when the transition would need more than [`MAX_STEPS`] steps.
pub fn continuous_preview<R: Reference + ?Sized>(
    plant: &LinearPlant,
    reference: &R,
    preview: f64,
    t: &[f64],
) -> Result<ContinuousPreview, PreviewError> {
    if !(preview.is_finite() && preview >= 0.0) {
        return Err(PreviewError::InvalidDuration { value: preview });
    }
    if t.len() > MAX_TIMES {
        return Err(PreviewError::TooManyTimes {
            count: t.len() as u64,
            max: MAX_TIMES,
        });
    }
    if let Some((i, v)) = t.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(PreviewError::InvalidTime {
            index: i as u64,
            value: *v,
        });
    }
    let nf = plant.normal_form();
    check_reference(reference, nf.r)?;
    let modal = Modal::new(nf)?;
    let mut out = ContinuousPreview {
        preview,
        t: t.to_vec(),
        u: Vec::with_capacity(t.len()),
        u_exact: Vec::with_capacity(t.len()),
    };
    let (t0, tf) = reference.transition();
    // Every time where a state is needed (t and t + T), the transition's ends and its
    // breakpoints, and a grid fine enough for the quadrature inside.
    let mut nodes: Vec<f64> = t.iter().flat_map(|&s| [s, s + preview]).collect();
    nodes.extend([t0, tf]);
    nodes.extend(
        reference
            .breakpoints(nf.r + 2)
            .into_iter()
            .filter(|b| *b > t0 && *b < tf),
    );
    nodes.sort_by(f64::total_cmp);
    nodes.dedup();
    let span = (tf - t0).max(0.0);
    let h = modal.step(span);
    let steps = if span > 0.0 { (span / h).ceil() } else { 0.0 };
    if steps.is_nan() || steps > MAX_STEPS as f64 {
        return Err(PreviewError::TooStiff {
            steps: if steps.is_finite() {
                steps as u64
            } else {
                u64::MAX
            },
            max: MAX_STEPS,
        });
    }
    let nodes = refine(&nodes, t0, tf, h);
    let (zs, zu) = modal.sweeps(&nodes, reference, t0, tf);
    let at = |s: f64| nodes.partition_point(|n| *n < s);
    let decay = modal.decay(preview);
    for &s in t {
        let (i, j) = (at(s), at(s + preview));
        let jet = reference.jet(s, nf.r);
        let base = nf
            .u_xi
            .iter()
            .enumerate()
            .map(|(k, c)| c * jet.d(k))
            .sum::<f64>()
            + jet.d(nf.r) / nf.g
            + modal.cs.dot(&zs[i]);
        let exact = base + modal.cu.dot(&zu[i]);
        let rest = modal.rest_u(reference.y(s + preview));
        let truncated = &zu[i] - &decay * (&zu[j] - rest);
        out.u_exact.push(exact);
        out.u.push(base + modal.cu.dot(&truncated));
    }
    Ok(out)
}

/// `nodes` with the gaps inside `[t0, tf]` split into steps of at most `h`.
fn refine(nodes: &[f64], t0: f64, tf: f64, h: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(nodes.len() + ((tf - t0) / h) as usize + 2);
    for w in nodes.windows(2) {
        let (a, b) = (w[0], w[1]);
        out.push(a);
        if h > 0.0 && a >= t0 && b <= tf && b - a > h {
            let n = ((b - a) / h).ceil();
            for k in 1..n as usize {
                out.push(a + (b - a) * k as f64 / n);
            }
        }
    }
    if let Some(last) = nodes.last() {
        out.push(*last);
    }
    out
}

/// The zero dynamics in modal coordinates.
struct Modal<'a> {
    nf: &'a LinearNormalForm,
    /// `L_s`, `L_u`.
    ls: DMatrix<f64>,
    lu: DMatrix<f64>,
    /// The rows of `T^{-1}` for each part.
    ts: DMatrix<f64>,
    tu: DMatrix<f64>,
    /// `u = .. + c_s . z_s + c_u . z_u`.
    cs: DVector<f64>,
    cu: DVector<f64>,
    /// `L_s^{-1}`, `L_u^{-1}` (no zero at the origin: the split refuses it).
    ls_inv: DMatrix<f64>,
    lu_inv: DMatrix<f64>,
    /// The largest modulus of the zeros.
    radius: f64,
}

impl<'a> Modal<'a> {
    fn new(nf: &'a LinearNormalForm) -> Result<Self, PreviewError> {
        let m = nf.m();
        if m == 0 {
            // No zero dynamics: the inverse is the feedthrough alone.
            let empty = DMatrix::zeros(0, 0);
            return Ok(Self {
                nf,
                ls: empty.clone(),
                lu: empty.clone(),
                ts: empty.clone(),
                tu: empty.clone(),
                cs: DVector::zeros(0),
                cu: DVector::zeros(0),
                ls_inv: empty.clone(),
                lu_inv: empty,
                radius: 0.0,
            });
        }
        let split = Split::new(&nf.q, DEFAULT_HYPERBOLICITY_TOL).map_err(LinearError::Split)?;
        let ns = split.n_stable;
        let nu = m - ns;
        let c = split.t.tr_mul(&nf.u_eta);
        let inv = |l: &DMatrix<f64>| {
            if l.is_empty() {
                return Ok(l.clone());
            }
            l.clone()
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: false })
        };
        let (ls, lu) = (split.stable_block(), split.unstable_block());
        Ok(Self {
            nf,
            ls_inv: inv(&ls)?,
            lu_inv: inv(&lu)?,
            ls,
            lu,
            ts: split.stable_rows(),
            tu: split.unstable_rows(),
            cs: c.rows(0, ns).into_owned(),
            cu: c.rows(ns, nu).into_owned(),
            radius: split
                .eigenvalues
                .iter()
                .map(|e| e.re.hypot(e.im))
                .fold(0.0, f64::max),
        })
    }

    /// The quadrature step inside the transition: at most `1 / |s|max` and 1/64 of it.
    fn step(&self, span: f64) -> f64 {
        let h = span / 64.0;
        if self.radius > 0.0 {
            h.min(1.0 / self.radius)
        } else {
            h
        }
    }

    /// `eta' = Q eta + f`: the forcing `f = R xi + b y^(r)` at `t`.
    fn forcing<R: Reference + ?Sized>(&self, reference: &R, t: f64) -> DVector<f64> {
        let nf = self.nf;
        let jet = reference.jet(t, nf.r);
        let mut f = &nf.b_top * jet.d(nf.r);
        for k in 0..nf.r {
            f += nf.r_xi.column(k) * jet.d(k);
        }
        f
    }

    /// The forcing at rest at `c`.
    fn forcing_at_rest(&self, c: f64) -> DVector<f64> {
        let nf = self.nf;
        if nf.r == 0 {
            &nf.b_top * c
        } else {
            nf.r_xi.column(0) * c
        }
    }

    /// `z_u*` at rest at `c`: `-L_u^{-1} F_u`.
    fn rest_u(&self, c: f64) -> DVector<f64> {
        -(&self.lu_inv * (&self.tu * self.forcing_at_rest(c)))
    }

    /// `e^{-L_u T}`.
    fn decay(&self, preview: f64) -> DMatrix<f64> {
        expm(&self.lu, -preview)
    }

    /// `z_s` forward from rest before `t0` and `z_u` backward from rest after `tf`, at the
    /// nodes (sorted, `t0` and `tf` among them).
    #[allow(clippy::type_complexity)]
    fn sweeps<R: Reference + ?Sized>(
        &self,
        nodes: &[f64],
        reference: &R,
        t0: f64,
        tf: f64,
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
        let (before, after) = reference.rest();
        let n = nodes.len();
        let mut zs = Vec::with_capacity(n);
        let rest_s = |c: f64| -(&self.ls_inv * (&self.ts * self.forcing_at_rest(c)));
        let mut stable = Stepper::new(self.ls.clone());
        let mut z = rest_s(before);
        for (k, &b) in nodes.iter().enumerate() {
            if k > 0 {
                let a = nodes[k - 1];
                z = if b <= t0 || a >= tf {
                    let rest = rest_s(if b <= t0 { before } else { after });
                    &rest + stable.exp(b - a) * (&z - &rest)
                } else {
                    let (e, w) = stable.matrices(b - a);
                    let mut next = e * &z;
                    for (i, wi) in w.iter().enumerate() {
                        next += wi * (&self.ts * self.forcing(reference, a + NODES[i] * (b - a)));
                    }
                    next
                };
            }
            zs.push(z.clone());
        }
        let mut zu = vec![DVector::zeros(self.lu.nrows()); n];
        let mut unstable = Stepper::new(-self.lu.clone());
        let mut z = self.rest_u(after);
        for k in (0..n).rev() {
            if k + 1 < n {
                let (a, b) = (nodes[k], nodes[k + 1]);
                z = if b <= t0 || a >= tf {
                    let rest = self.rest_u(if b <= t0 { before } else { after });
                    &rest + unstable.exp(b - a) * (&z - &rest)
                } else {
                    // z(a) = e^{-L h} z(b) - int_0^h e^{-L s} F(a + s) ds: the stepper's
                    // weights are e^{-L (h - s_i)}, so the nodes run mirrored.
                    let (e, w) = unstable.matrices(b - a);
                    let mut next = e * &z;
                    for (i, wi) in w.iter().enumerate() {
                        let s = a + (1.0 - NODES[i]) * (b - a);
                        next -= wi * (&self.tu * self.forcing(reference, s));
                    }
                    next
                };
            }
            zu[k] = z.clone();
        }
        (zs, zu)
    }
}

/// The matrices of one step of `z' = L z + F` of length `h`: `e^{L h}` and the quadrature
/// weights `h w_i e^{L h (1 - c_i)}`, kept for the last step length (a uniform grid reuses them).
struct Stepper {
    l: DMatrix<f64>,
    /// The step length's bits (NaN's before the first step), `e^{L h}`, the weights.
    bits: u64,
    e: DMatrix<f64>,
    w: Vec<DMatrix<f64>>,
}

impl Stepper {
    fn new(l: DMatrix<f64>) -> Self {
        Self {
            l,
            bits: f64::NAN.to_bits(),
            e: DMatrix::zeros(0, 0),
            w: Vec::new(),
        }
    }

    fn exp(&self, h: f64) -> DMatrix<f64> {
        expm(&self.l, h)
    }

    fn matrices(&mut self, h: f64) -> (&DMatrix<f64>, &[DMatrix<f64>]) {
        if self.bits != h.to_bits() {
            self.e = self.exp(h);
            self.w = NODES
                .iter()
                .zip(WEIGHTS)
                .map(|(c, w)| expm(&self.l, h * (1.0 - c)) * (h * w))
                .collect();
            self.bits = h.to_bits();
        }
        (&self.e, &self.w)
    }
}

/// `e^{L s}` (the empty matrix for an empty `L`).
fn expm(l: &DMatrix<f64>, s: f64) -> DMatrix<f64> {
    if l.is_empty() {
        l.clone()
    } else {
        (l * s).exp()
    }
}
