//! The dispatcher: [`invert`] builds the [`PicardProblem`], hands it to the method's solver
//! (the exponential convolution for linear zero dynamics, the sweeps or the spectral method,
//! with `auto`'s fall-back from one to the other) and
//! assembles the [`StableInverse`] from the solver's halves.

use nalgebra::allocator::Allocator;
use nalgebra::DefaultAllocator;

use super::assemble::assemble;
use super::error::InversionError;
use super::note::{add_note, stiff_note};
use super::observer::Observer;
use super::options::{InversionOptions, Method, STIFF};
use super::problem::{PicardProblem, Start};
use super::solution::StableInverse;
use super::{linear, spectral, sweeps};
use crate::reference::Reference;
use crate::system::NormalForm;

/// Solve the stable inversion problem for `system` and the desired output `reference`.
///
/// See the [module documentation](super) for the two methods. Progress is reported to
/// `observer` after each iteration (pass [`NoObserver`](super::NoObserver) for none).
///
/// # Errors
/// [`InversionError`]: invalid options, window or reference (not smooth enough for the
/// system's relative degree); non-hyperbolic zero dynamics ([`InversionError::Split`]);
/// divergence ([`InversionError::Diverged`], with the iteration and the last change); the
/// iteration cap ([`InversionError::IterationCap`]) unless `accept_unconverged`; a failed replay.
pub fn invert<S, R>(
    system: &S,
    reference: &R,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<StableInverse<S, R>, InversionError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    invert_from(system, reference, opts, None, observer)
}

/// [`invert`] with the stable part given at the window's start ([`Start`]; `None`: zero,
/// the rest before the move).
///
/// # Errors
/// As [`invert`] and [`PicardProblem::with_start`].
pub(crate) fn invert_from<S, R>(
    system: &S,
    reference: &R,
    opts: &InversionOptions,
    start: Option<Start>,
    observer: &mut dyn Observer,
) -> Result<StableInverse<S, R>, InversionError>
where
    S: NormalForm + Clone,
    R: Reference + Clone,
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    let mut problem = PicardProblem::with_start(system, reference, opts, start)?;
    let outcome = match problem.method {
        // `Auto` chose collocation; where its mesh would be too large (a sampled reference with
        // more breakpoints than MAX_PIECES) or, for a nonlinear plant, its linearised iteration
        // does not contract, the sweeps solve it, and the note says why (and whether they ran
        // at their stability limit).
        Method::Spectral if opts.method == Method::Auto => {
            match spectral::solve(&problem, opts, observer) {
                Err(InversionError::TooManyPieces { pieces, max, .. }) => {
                    fall_back(
                        &mut problem,
                        &format!("the spectral mesh would need {pieces:.0} pieces (at most {max})"),
                    );
                    sweeps::solve(&problem, opts, observer)
                }
                Err(InversionError::Diverged { .. }) if !system.exact_tails() => {
                    fall_back(&mut problem, "the spectral method did not converge");
                    sweeps::solve(&problem, opts, observer)
                }
                result => result,
            }
        }
        Method::Spectral => spectral::solve(&problem, opts, observer),
        // PicardProblem::new resolves to Modal only for linear zero dynamics.
        Method::Modal => match system.linear_zero_dynamics() {
            Some(lz) => linear::solve(&problem, &lz),
            None => Err(InversionError::NotLinear {
                kind: system.kind().to_string(),
            }),
        },
        Method::Auto | Method::Exact | Method::Paper => sweeps::solve(&problem, opts, observer),
    }?;
    assemble(&problem, opts, outcome)
}

/// Switch `problem` from the collocation `auto` chose to the exact sweeps, noting `why` (and
/// that the sweeps are stiff there, if they are).
fn fall_back<S: NormalForm, R: Reference>(problem: &mut PicardProblem<'_, S, R>, why: &str)
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    problem.method = Method::Exact;
    let (t0, tf) = problem.reference.transition();
    let mut note = format!("method auto: {why}; solved by the exact sweeps");
    if problem.fastest * (tf - t0) > STIFF {
        note.push_str("; ");
        note.push_str(&stiff_note(
            problem.fastest,
            tf - t0,
            "check u_d against a run at a tighter rtol",
        ));
    }
    add_note(&mut problem.note, note);
}
