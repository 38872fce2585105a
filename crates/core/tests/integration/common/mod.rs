//! Helpers shared by the integration tests.

#![allow(dead_code)] // each test binary uses its own subset

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};
use stinv::integrate::{Control, StepRecord};

/// A step callback from a stop predicate on `(t, y)` at each accepted step's end (what the
/// integrators' `until` variants took before the step callbacks replaced them).
pub fn until<D: Dim, R: StepRecord<D>>(
    mut stop: impl FnMut(f64, &OVector<f64, D>) -> Control,
) -> impl FnMut(&R) -> Control
where
    DefaultAllocator: Allocator<D>,
{
    move |step: &R| {
        let t = step.t_new();
        stop(t, &step.eval(t))
    }
}
