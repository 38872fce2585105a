//! The replay check of an inverse: the plant fed open loop with `u_d` from the desired state.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, OVector};

use super::error::InversionError;
use super::grid::named_grid;
use super::solution::{EvalHint, StableInverse};
use crate::integrate::{dop853, Control, DenseStep, IntegrateError, Options};
use crate::linalg::split::eigenvalues;
use crate::reference::{integration_breakpoints, Reference};
use crate::system::{jacobians, output_gradient, Jet, NormalForm};

/// What [`replay`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Replay {
    /// The largest `|y - y_d|`.
    pub max_error: f64,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// The number of segments the window was cut into (1 unless the plant is unstable).
    pub segments: usize,
}

/// The amplification of the integration error a replay segment may see: segments of an
/// unstable plant last `ln(REPLAY_GROWTH) / sigma` for its largest growth rate `sigma`.
pub const REPLAY_GROWTH: f64 = 10.0;

/// The most segments a replay is cut into; a plant that would need more (it grows faster than
/// `ln(10) * MAX_REPLAY_SEGMENTS / T` over a window of length `T`) is not replayed
/// ([`InversionError::ReplayTooUnstable`]).
pub const MAX_REPLAY_SEGMENTS: usize = 10_000;

/// The step attempts of a whole replay, over all its segments: a stiff plant (poles far left
/// for an explicit integrator) fails with [`IntegrateError::TooManySteps`](crate::integrate::IntegrateError::TooManySteps)
/// after this many instead of integrating for hours.
pub const REPLAY_MAX_STEPS: usize = 1_000_000;

/// The largest real part of the plant's linearisation at the rest states of the start and the
/// final output (`0` if it cannot be computed).
fn growth_rate<S: NormalForm, R: Reference>(inv: &StableInverse<S, R>) -> f64
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let (c0, c1) = inv.reference.rest();
    let mut sigma = 0.0f64;
    for c in [c0, c1] {
        let Ok(w) = inv.system.equilibrium(c) else {
            continue;
        };
        let jet = Jet::constant(c, inv.order);
        let Ok((_, u)) = inv.system.internal(&w, &jet) else {
            continue;
        };
        let x = inv.system.full_state(&w, &jet);
        if let Ok((a, _)) = jacobians(&inv.system, &x, u) {
            if let Ok(ev) = eigenvalues(&a) {
                sigma = ev.iter().fold(sigma, |m, e| m.max(e.re));
            }
        }
    }
    sigma
}

/// Points of the window at which [`state_scale`] samples the desired state.
const SCALE_POINTS: usize = 64;

/// The size of the desired state relative to the output, `max |x_d|_inf / max |y_d|` over
/// [`SCALE_POINTS`] times of the window (`1` where either is zero).
fn state_scale<S, R>(inv: &StableInverse<S, R>, ta: f64, tb: f64) -> Result<f64, InversionError>
where
    S: NormalForm,
    R: Reference,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let (mut x_max, mut y_max) = (0.0f64, 0.0f64);
    for k in 0..=SCALE_POINTS {
        let t = ta + (tb - ta) * k as f64 / SCALE_POINTS as f64;
        let x = inv.eval(t)?.x;
        x_max = x.iter().fold(x_max, |m, v| m.max(v.abs()));
        y_max = y_max.max(inv.reference.y(t).abs());
    }
    let scale = x_max / y_max;
    Ok(if scale.is_finite() && scale > 0.0 {
        scale
    } else {
        1.0
    })
}

/// Integrate the plant open loop from the desired state with `u_d(t)` and return the maximum
/// `|y - y_d|` (at every accepted step and on a grid of spacing `check_dt`) over the window.
///
/// The plant is integrated with DOP853 (at the replay's tight tolerances it needs a fraction of
/// DOPRI5's evaluations), whatever integrator the sweeps used. For a plant that is unstable
/// itself (the cart-pole's pendulum) a single integration over the window would amplify its
/// own error by `e^{sigma T}`: the window is then cut into segments of length
/// `ln(10) / sigma`, each restarted from the desired state, so that the figure measures the
/// inverse, not the plant's instability.
///
/// # Errors
/// [`InversionError::Replay`] if the integration fails.
pub fn replay<S, R>(
    inv: &StableInverse<S, R>,
    rtol: f64,
    atol: f64,
    check_dt: f64,
) -> Result<Replay, InversionError>
where
    S: NormalForm,
    R: Reference,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let system = inv.system();
    let reference = &inv.reference;
    let order = inv.order;
    let (ta, tb) = (inv.t_start, inv.t_end);
    let sigma = growth_rate(inv);
    let needed = ((tb - ta) * sigma / REPLAY_GROWTH.ln()).ceil();
    let segments = if needed.is_nan() || needed <= 1.0 {
        1
    } else if needed <= MAX_REPLAY_SEGMENTS as f64 {
        needed as usize
    } else {
        return Err(InversionError::ReplayTooUnstable {
            growth: sigma,
            segments: needed,
            max: MAX_REPLAY_SEGMENTS,
        });
    };
    // One budget of step attempts for all the segments.
    let mut budget = REPLAY_MAX_STEPS;
    let x_start = inv.eval(ta)?.x;
    // A linear plant's states are in the units of its realisation, which may be 1e6 times its
    // output: the absolute tolerance, given for the output, grows with them (a component
    // crossing zero under a tolerance 1e-6 of its size would drive the step size to
    // underflow). It never shrinks: a companion form's smallest components are round-off
    // far below the output and cannot be resolved relative to themselves.
    let atol = if system.exact_tails() {
        atol * state_scale(inv, ta, tb)?.max(1.0)
    } else {
        atol
    };
    // The smallest step relative to the window: a plant in microseconds takes steps of 1e-9.
    let h_min = Options::default().h_min.min(1e-13 * (tb - ta));
    // The output's feedthrough: only then does y need u at the sampled times.
    let feedthrough = output_gradient(system, &x_start, 0.0).1 != 0.0;
    let grid = named_grid(ta, tb, check_dt, "check_dt")?;
    let mut breaks = integration_breakpoints(reference, order);
    let mut err = 0.0f64;
    let mut evals = 0;
    let mut next = 0;
    for k in 0..segments {
        let a = ta + (tb - ta) * k as f64 / segments as f64;
        let b = if k + 1 == segments {
            tb
        } else {
            ta + (tb - ta) * (k + 1) as f64 / segments as f64
        };
        let x0 = if k == 0 {
            x_start.clone()
        } else {
            inv.eval(a)?.x
        };
        let mut hint = EvalHint::default();
        let mut input = |t: f64| -> Option<f64> {
            let w = inv.w_hint(t, &mut hint);
            system
                .internal(&w, &reference.jet(t, order))
                .ok()
                .map(|(_, u)| u)
        };
        let f = |t: f64, x: &OVector<f64, S::State>| -> OVector<f64, S::State> {
            match input(t).map(|u| system.rhs(x, u)) {
                Some(Ok(dx)) => dx,
                _ => OVector::<f64, S::State>::from_element_generic(
                    x.shape_generic().0,
                    nalgebra::U1,
                    f64::NAN,
                ),
            }
        };
        let mut out_hint = EvalHint::default();
        let mut y_err = |t: f64, x: &OVector<f64, S::State>| -> f64 {
            let u = if feedthrough {
                let w = inv.w_hint(t, &mut out_hint);
                system
                    .internal(&w, &reference.jet(t, order))
                    .map_or(f64::NAN, |(_, u)| u)
            } else {
                0.0
            };
            let e = (system.output(x, u) - reference.y(t)).abs();
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        };
        // |y - y_d| at every step end and at the check-grid times inside each step, read from
        // the step's own dense record (no stored solution, no second pass).
        breaks.retain(|&t| t > ta && t < tb);
        if budget == 0 {
            return Err(InversionError::Replay(IntegrateError::TooManySteps {
                t: a,
                max_steps: REPLAY_MAX_STEPS,
            }));
        }
        let opts = Options {
            rtol,
            atol,
            max_steps: budget,
            dense: false,
            h_min,
            ..Options::default()
        };
        let sol = dop853(
            f,
            a,
            x0,
            b,
            &breaks,
            &opts,
            |step: &DenseStep<S::State, 8>| {
                let t_new = step.t_new();
                while next < grid.len() && grid[next] <= t_new {
                    err = err.max(y_err(grid[next], &step.eval(grid[next])));
                    next += 1;
                }
                err = err.max(y_err(t_new, &step.eval(t_new)));
                Control::Continue
            },
        )
        .map_err(|e| {
            // The segment's share ran out: report the whole replay's budget.
            InversionError::Replay(match e {
                IntegrateError::TooManySteps { t, .. } => IntegrateError::TooManySteps {
                    t,
                    max_steps: REPLAY_MAX_STEPS,
                },
                other => other,
            })
        })?;
        evals += sol.stats.rhs_evals;
        budget = budget.saturating_sub(sol.stats.accepted + sol.stats.rejected);
    }
    Ok(Replay {
        max_error: err,
        rhs_evals: evals,
        segments,
    })
}
