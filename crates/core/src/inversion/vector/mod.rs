//! The exact stable inverse of a square nonlinear plant with several inputs and outputs
//! ([`VectorNormalForm`]): one reference per output, each with its own transition.
//!
//! The bounded solution of the reference dynamics `w' = p(w, jets(t))` with
//! `w -> w*(y(-inf))` as `t -> -inf` and `w -> w*(y(+inf))` as `t -> +inf` (the boundary value
//! problem (19)-(20) of the paper, for a vector output): on the window by piecewise Chebyshev
//! collocation and Newton's method (`collocation.rs`), outside it along the linearised
//! manifolds of the rests (the tails, exact to second order in their size, which the automatic
//! window makes `tail_tol` of their size at the transitions). The window is the union of the
//! transitions padded before by `ln(1/tail_tol) / sigma_u` (the slowest unstable rate at the
//! start rest) and after by `ln(1/tail_tol) / sigma_s` (the slowest stable rate at the end
//! rest), each at most `max_padding`, as for one output
//! ([`InversionOptions`]); `window` or `padding` set it outright.
//! A plant with no internal state (as many outputs as degrees of freedom reach) has no zero
//! dynamics: its inverse is the input along the references, computed pointwise.
//!
//! ```
//! use stinv::inversion::vector::invert_vector;
//! use stinv::plants::mimo_mechanical::MimoMechanicalSpec;
//! use stinv::reference::Trajectory;
//! use stinv::InversionOptions;
//!
//! // The PVTOL aircraft (see `stinv::plants::mimo_mechanical`): x moves by 1 over [1, 3] s,
//! // z is held.
//! let spec: MimoMechanicalSpec = toml::from_str(r#"
//!     q = ["x", "z", "th"]
//!     mass = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
//!     forces = [0, 1, 0]
//!     input = [["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]]
//!     output = ["x", "z"]
//!     parameters = { eps = 0.1 }
//! "#)?;
//! let plant = spec.plant()?;
//! let refs = vec![Trajectory::septic(1.0, 3.0, 0.0, 1.0)?, Trajectory::septic(1.0, 3.0, 0.0, 0.0)?];
//! let inverse = invert_vector(&plant, refs, &InversionOptions::default())?;
//! let s = inverse.sample_at(&[0.0, 2.0, 10.0])?;
//! // At rest, hover: thrust 1 (gravity), no rolling moment.
//! assert!((s.u[(0, 0)] - 1.0).abs() < 1e-3 && (s.u[(2, 0)] - 1.0).abs() < 1e-9);
//! // The bank angle leans before the move starts (the non-causal part).
//! assert!(s.x[(0, 2)].abs() > 1e-4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod blocks;
mod collocation;
mod inverse;

pub use collocation::MAX_UNKNOWNS;
pub use inverse::VectorInverse;

use nalgebra::DVector;

use super::{InversionError, InversionOptions};
use crate::linalg::Split;
use crate::reference::{check_reference, integration_breakpoints, Reference};
use crate::system::{vector_linearisation, VectorNormalForm};
use collocation::{Basis, Problem, DEGREE};

/// The exact stable inverse of `system` for the references `refs`, one per output in the order
/// of the outputs. Uses `opts.window`, `opts.padding`, `opts.tail_tol`, `opts.max_padding`,
/// `opts.rtol` (the collocation's resolution), `opts.max_iterations` (Newton's),
/// `opts.hyperbolicity_tol` and `opts.check_dt` (the grid of [`VectorInverse::u_max`]).
///
/// # Errors
/// [`InversionError::ReferenceCount`] for a number of references other than the outputs;
/// [`InversionError::Reference`] for a reference not smooth enough for its output's relative
/// degree; [`InversionError::VectorSplit`] for zero dynamics that are not hyperbolic at a
/// rest; [`InversionError::SplitMismatch`]; [`InversionError::InvalidWindow`];
/// [`InversionError::SlowZeroDynamics`] when a tail does not decay within `max_padding`;
/// [`InversionError::System`] for a failed evaluation of the plant (a singular decoupling
/// matrix along the solution, say); [`InversionError::Diverged`] or
/// [`InversionError::IterationCap`] when Newton's method fails.
pub fn invert_vector<S, R>(
    system: &S,
    refs: Vec<R>,
    opts: &InversionOptions,
) -> Result<VectorInverse<S, R>, InversionError>
where
    S: VectorNormalForm + Clone,
    R: Reference + Clone,
{
    opts.validate()?;
    let m = system.outputs();
    if refs.len() != m {
        return Err(InversionError::ReferenceCount {
            given: refs.len(),
            outputs: m,
        });
    }
    let degrees = system.relative_degrees();
    for (r, &d) in refs.iter().zip(&degrees) {
        check_reference(r, d)?;
    }
    let c0: Vec<f64> = refs.iter().map(|r| r.rest().0).collect();
    let c1: Vec<f64> = refs.iter().map(|r| r.rest().1).collect();
    let t0 = refs
        .iter()
        .map(|r| r.transition().0)
        .fold(f64::INFINITY, f64::min);
    let tf = refs
        .iter()
        .map(|r| r.transition().1)
        .fold(f64::NEG_INFINITY, f64::max);
    let split = |c: &[f64]| -> Result<(DVector<f64>, Split<nalgebra::Dyn>), InversionError> {
        let (w, a) = vector_linearisation(system, c).map_err(InversionError::System)?;
        let s = Split::new(&a, opts.hyperbolicity_tol).map_err(|error| {
            InversionError::VectorSplit {
                at: c.to_vec(),
                error,
            }
        })?;
        Ok((w, s))
    };
    let (w0, split0) = split(&c0)?;
    let (w1, split1) = split(&c1)?;
    if split0.n_stable != split1.n_stable {
        return Err(InversionError::SplitMismatch {
            start: split0.n_stable,
            end: split1.n_stable,
        });
    }
    let mut note = None;
    let window = match (opts.window, opts.padding) {
        (Some(w), _) => w,
        (None, Some(p)) => [t0 - p, tf + p],
        (None, None) => {
            let ln = (1.0 / opts.tail_tol).ln();
            let pad = |rate: Option<f64>, at: &[f64], eig: &Split<nalgebra::Dyn>| {
                let Some(rate) = rate else { return Ok(0.0) };
                let needed = ln / rate;
                if needed > opts.max_padding {
                    let e = eig
                        .eigenvalues
                        .iter()
                        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
                        .copied()
                        .unwrap_or(crate::linalg::split::Eigenvalue { re: rate, im: 0.0 });
                    return Err(InversionError::SlowZeroDynamics {
                        at: at.first().copied().unwrap_or(0.0),
                        re: e.re,
                        im: e.im,
                        max_padding: opts.max_padding,
                        needed,
                    });
                }
                Ok(needed)
            };
            let before = pad(split0.slowest_unstable_rate(), &c0, &split0)?;
            let after = pad(split1.slowest_stable_rate(), &c1, &split1)?;
            if before == 0.0 && after == 0.0 && system.internal_dim() > 0 {
                note = Some("no padding: the zero dynamics have no tails".to_string());
            }
            [t0 - before, tf + after]
        }
    };
    if !(window[0] <= t0 && window[1] >= tf && window[0] < window[1]) {
        return Err(InversionError::InvalidWindow {
            t_start: window[0],
            t_end: window[1],
            t0,
            tf,
        });
    }
    let dim = system.internal_dim();
    let basis = Basis::new(DEGREE);
    let nodal = if dim == 0 {
        None
    } else {
        let fastest = split0
            .eigenvalues
            .iter()
            .chain(&split1.eigenvalues)
            .map(|e| e.re.hypot(e.im))
            .fold(0.0f64, f64::max);
        let edges = mesh(&refs, &degrees, window, fastest, dim, (t0, tf))?;
        let problem = Problem {
            system,
            refs: &refs,
            degrees: degrees.clone(),
            start_rows: split0.stable_rows(),
            w0: w0.clone(),
            end_rows: split1.unstable_rows(),
            w1: w1.clone(),
            rtol: opts.rtol,
            max_iterations: opts.max_iterations,
        };
        // The guess: the start rest before the transitions, the end rest after, blended.
        let guess = |t: f64| {
            let s = if tf > t0 {
                ((t - t0) / (tf - t0)).clamp(0.0, 1.0)
            } else if t < t0 {
                0.0
            } else {
                1.0
            };
            &w0 * (1.0 - s) + &w1 * s
        };
        Some(problem.solve(&basis, edges, guess)?)
    };
    inverse::VectorInverse::new(inverse::Parts {
        system: system.clone(),
        refs,
        degrees,
        window,
        transition: (t0, tf),
        basis,
        nodal,
        w0,
        w1,
        split0,
        split1,
        note,
        check_dt: opts.check_dt,
    })
}

/// The mesh on `window`: cut at the references' transition ends and breakpoints, pieces of at
/// most `3 / fastest`, and every transition in at least four pieces.
///
/// # Errors
/// [`InversionError::InvalidWindow`] for a window too short for the round-off of its times
/// (a transition at `t = 1e14` s, say); [`InversionError::CollocationUnresolved`] when the
/// mesh alone would exceed [`MAX_UNKNOWNS`] (counted before anything is allocated).
fn mesh<R: Reference>(
    refs: &[R],
    degrees: &[usize],
    [a, b]: [f64; 2],
    fastest: f64,
    dim: usize,
    transition: (f64, f64),
) -> Result<Vec<f64>, InversionError> {
    // Cuts closer than this are one: a few ulps of the times, and 1e-12 of the window.
    let ulp = f64::EPSILON * a.abs().max(b.abs());
    let merge = 1e-12 * (b - a) + 8.0 * ulp;
    if b - a <= 1e6 * ulp {
        return Err(InversionError::InvalidWindow {
            t_start: a,
            t_end: b,
            t0: transition.0,
            tf: transition.1,
        });
    }
    let mut cuts = vec![a, b];
    let mut shortest = f64::INFINITY;
    for (r, &d) in refs.iter().zip(degrees) {
        let (t0, tf) = r.transition();
        if tf > t0 {
            shortest = shortest.min(tf - t0);
        }
        cuts.extend([t0, tf]);
        cuts.extend(integration_breakpoints(r, d));
    }
    cuts.retain(|t| t.is_finite() && *t > a + merge && *t < b - merge);
    cuts.push(a);
    cuts.push(b);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|x, y| (*x - *y).abs() <= merge);
    let mut hmax = if fastest > 0.0 { 3.0 / fastest } else { b - a };
    if shortest.is_finite() {
        hmax = hmax.min(shortest / 4.0);
    }
    let counts: Vec<f64> = cuts
        .windows(2)
        .map(|w| ((w[1] - w[0]) / hmax).ceil().max(1.0))
        .collect();
    let pieces: f64 = counts.iter().sum();
    let unknowns = (pieces * DEGREE as f64 + 1.0) * dim as f64;
    if unknowns.is_nan() || unknowns > MAX_UNKNOWNS as f64 {
        return Err(InversionError::CollocationUnresolved {
            pieces: pieces.min(usize::MAX as f64) as usize,
            unknowns: unknowns.min(usize::MAX as f64) as usize,
            max: MAX_UNKNOWNS,
        });
    }
    let mut edges = vec![cuts[0]];
    for (w, &k) in cuts.windows(2).zip(&counts) {
        let k = k as usize;
        let len = w[1] - w[0];
        for i in 1..=k {
            edges.push(if i == k {
                w[1]
            } else {
                w[0] + len * i as f64 / k as f64
            });
        }
    }
    Ok(edges)
}
