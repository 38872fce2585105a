//! The preview a tolerance needs, from the unstable zeros.

use super::{PreviewError, MAX_PREVIEW};
use crate::plants::linear::mimo::MimoPlant;
use crate::plants::linear::DiscretePlant;

/// The preview (in samples) at which the truncation factor `|z_u|^{-(N - d)}` falls to `tol`:
/// `N = d + ceil(ln(1 / tol) / ln |z_u|)`, `|z_u|` the smallest modulus of the unstable zeros
/// and `d` the delay. The error of [`PreviewInverse`](super::PreviewInverse) relative to the
/// exact stable inverse is of that order times the size of the reference's change beyond the
/// preview. Without unstable zeros the causal inverse is exact: `N = d`.
///
/// # Errors
/// [`PreviewError::InvalidTolerance`] for `tol` outside `(0, 1)`; [`PreviewError::Plant`] when
/// the zeros cannot be computed; [`PreviewError::TooLong`] when the preview needed exceeds
/// [`MAX_PREVIEW`] (a zero very close to the unit circle).
pub fn preview_for_tolerance(plant: &DiscretePlant, tol: f64) -> Result<usize, PreviewError> {
    if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
        return Err(PreviewError::InvalidTolerance { value: tol });
    }
    let d = plant.delay();
    let radius = plant
        .zeros()?
        .iter()
        .map(|e| e.re.hypot(e.im))
        .filter(|r| *r > 1.0)
        .reduce(f64::min);
    steps_for(radius, d, tol)
}

/// [`preview_for_tolerance`] for a square discrete [`MimoPlant`]: `N = r_max +
/// ceil(ln(1 / tol) / ln |z_u|)`, `|z_u|` the smallest modulus of the unstable transmission
/// zeros and `r_max` the largest delay (the preview [`MimoPreviewInverse`](super::MimoPreviewInverse)
/// needs at least); `r_max` without unstable zeros.
///
/// # Errors
/// [`PreviewError::ContinuousPlant`] for a continuous plant; as [`preview_for_tolerance`].
pub fn mimo_preview_for_tolerance(plant: &MimoPlant, tol: f64) -> Result<usize, PreviewError> {
    if plant.dt().is_none() {
        return Err(PreviewError::ContinuousPlant {
            states: plant.n(),
            outputs: plant.m(),
        });
    }
    if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
        return Err(PreviewError::InvalidTolerance { value: tol });
    }
    let d = plant.relative_degrees().iter().copied().max().unwrap_or(0);
    let radius = plant
        .zeros()?
        .iter()
        .map(|e| e.re.hypot(e.im))
        .filter(|r| *r > 1.0)
        .reduce(f64::min);
    steps_for(radius, d, tol)
}

/// `d + ceil(ln(1 / tol) / ln r)` (`d` without an unstable zero), at most [`MAX_PREVIEW`].
fn steps_for(radius: Option<f64>, d: usize, tol: f64) -> Result<usize, PreviewError> {
    let Some(r) = radius else {
        return Ok(d);
    };
    let steps = ((1.0 / tol).ln() / r.ln()).ceil();
    let total = steps + d as f64;
    if !(total.is_finite() && total <= MAX_PREVIEW as f64) {
        return Err(PreviewError::TooLong {
            preview: if total.is_finite() {
                total as u64
            } else {
                u64::MAX
            },
            max: MAX_PREVIEW,
        });
    }
    Ok(total as usize)
}
