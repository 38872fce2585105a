//! The offline preview inverse of a continuous linear plant: `u(t)` from `y_d` on
//! `(-inf, t + T]` only, the reference held at `y_d(t + T)` beyond.

use super::PreviewError;
use crate::linalg::split::DEFAULT_HYPERBOLICITY_TOL;
use crate::plants::linear::modal::Modal;
use crate::plants::linear::LinearPlant;
use crate::reference::{check_reference, Reference};

/// The most integration steps over the transition (a zero far from the origin over a long
/// transition needs `|s| (t_f - t_0)` of them).
pub use crate::plants::linear::modal::MAX_STEPS;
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
    let modal = Modal::new(&nf.q, DEFAULT_HYPERBOLICITY_TOL)?;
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
    modal
        .check_steps((tf - t0).max(0.0), (tf - t0).max(0.0))
        .map_err(|steps| PreviewError::TooStiff {
            steps,
            max: MAX_STEPS,
        })?;
    let nodes = modal.refine(&nodes, t0, tf, tf - t0);
    let forcing = |s: f64, f: &mut nalgebra::DVector<f64>| {
        let jet = reference.jet(s, nf.r);
        f.copy_from(&nf.b_top);
        *f *= jet.d(nf.r);
        for k in 0..nf.r {
            f.axpy(jet.d(k), &nf.r_xi.column(k), 1.0);
        }
    };
    let at_rest = |c: f64| {
        if nf.r == 0 {
            &nf.b_top * c
        } else {
            nf.r_xi.column(0) * c
        }
    };
    let (before, after) = reference.rest();
    let (zs, zu) = modal.sweeps(
        &nodes,
        &forcing,
        &at_rest(before),
        &at_rest(after),
        (t0, tf, tf - t0),
    );
    let at = |s: f64| nodes.partition_point(|n| *n < s);
    let decay = modal.decay(preview);
    let cs = modal.cols_s.tr_mul(&nf.u_eta);
    let cu = modal.cols_u.tr_mul(&nf.u_eta);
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
            + cs.dot(&zs[i]);
        let exact = base + cu.dot(&zu[i]);
        let rest = modal.rest_u(&at_rest(reference.y(s + preview)));
        let truncated = &zu[i] - &decay * (&zu[j] - rest);
        out.u_exact.push(exact);
        out.u.push(base + cu.dot(&truncated));
    }
    Ok(out)
}
