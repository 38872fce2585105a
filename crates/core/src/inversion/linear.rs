//! Linear zero dynamics solved as a linear problem ([`Method::Modal`](super::Method::Modal)):
//! `w' = Q w + R xi_d + b y_d^(r)` has the bounded solution of the causal (stable modes) and
//! anti-causal (unstable modes) exponential convolutions of its forcing, computed in the
//! modal coordinates of the problem's own split at the start output
//! ([`Modal`](crate::plants::linear::modal)). There is no Picard iteration and no integrator
//! tolerance.
//!
//! The dense output is exact at the nodes of a piecewise Chebyshev-Lobatto interpolant of
//! degree [`DEGREE`]: the window is cut at the reference's breakpoints and into pieces with
//! `h |lambda|max <= 1/2` ([`Modal::dense_edges`](crate::plants::linear::modal)), the
//! convolution is evaluated at every node, and between nodes the interpolant's error is that of
//! degree-8 interpolation of `e^{lambda t}` over `h |lambda| <= 1/2`, about
//! `2 (1/4)^9 / 9! = 1.5e-11` of the solution's size (polynomial forcing of degree 8 or less,
//! a septic's say, is interpolated exactly).
//!
//! A reference that is a polynomial on each piece of its transition is solved in closed form
//! instead ([`Polynomial`]): exact up to rounding, which its guard bounds at about `2e-10` of
//! a coordinate (cancellation up to `1e6` in its particular solution); where the guard refuses,
//! the quadrature above solves it.

use std::cell::Cell;
use std::sync::Arc;

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, OVector, U1};

use super::assemble::Outcome;
use super::cheb_dense::ChebDense;
use super::error::InversionError;
use super::monitor::Termination;
use super::problem::PicardProblem;
use super::solution::{Half, HalfDense};
use crate::integrate::Stats;
use crate::linalg::chebyshev::{barycentric_weights, lobatto_points};
use crate::plants::linear::exact::Polynomial;
use crate::plants::linear::modal::Modal;
use crate::reference::Reference;
use crate::system::{LinearZeroDynamics, NormalForm};

/// The degree of the dense output's pieces.
pub(crate) const DEGREE: usize = 8;

/// The most values (pieces x nodes x internal states) of one dense output: 2e7 (160 MB).
const MAX_VALUES: usize = 20_000_000;

/// The bounded solution of the linear zero dynamics `lz` of `problem`'s system by exponential
/// convolution, as the two halves of the split (one shared interpolant).
///
/// # Errors
/// [`InversionError::TooManyModalPieces`] when the window needs more than [`MAX_VALUES`]
/// stored values; [`InversionError::Split`] when a block of the split cannot be inverted.
pub(crate) fn solve<S, R>(
    problem: &PicardProblem<'_, S, R>,
    lz: &LinearZeroDynamics,
) -> Result<Outcome<S::Internal>, InversionError>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let split = &problem.split0;
    let (c0, c1) = problem.reference.rest();
    let modal = Modal::from_split(split).map_err(|_| InversionError::Split {
        at: c0,
        error: crate::linalg::SplitError::Defective {
            condition: f64::INFINITY,
        },
    })?;
    let nw = problem.w0.len();
    let order = problem.order;
    // The forcing `R xi_d + b y_d^(r)` is `[R | b]` times the jet `(y_d, .., y_d^(r))`.
    let r = lz.r_xi.ncols();
    let input = DMatrix::from_fn(
        nw,
        r + 1,
        |i, k| {
            if k < r {
                lz.r_xi[(i, k)]
            } else {
                lz.b_top[i]
            }
        },
    );
    // The split's coordinates of w0 (subtracted from the modal ones).
    let w0 = DVector::from_fn(nw, |i, _| problem.w0[i]);
    let (s0, u0) = (&modal.ts * &w0, &modal.tu * &w0);
    let dim = problem.w0.shape_generic().0;
    if let Some(exact) = closed_form(problem, &modal, &input, r, &s0, &u0) {
        let half = |d: Arc<Polynomial>| Half {
            dense: HalfDense::Exact(d),
            outside: OVector::<f64, S::Internal>::zeros_generic(dim, U1),
        };
        let exact = Arc::new(exact);
        return Ok(Outcome {
            stable: half(exact.clone()),
            unstable: half(exact),
            changes: Vec::new(),
            termination: Termination::Linear,
            stats: Stats::default(),
        });
    }
    let (t0, tf) = problem.reference.transition();
    let span = (tf - t0).max(0.0);
    let max_pieces = MAX_VALUES / ((DEGREE + 1) * nw.max(1));
    let edges = modal
        .dense_edges(&problem.breaks, problem.window, (t0, tf, span), max_pieces)
        .map_err(|pieces| InversionError::TooManyModalPieces {
            pieces: pieces as f64,
            max: max_pieces,
            fastest: problem.fastest,
            span,
        })?;
    let points = lobatto_points(DEGREE);
    // The nodes: each piece's Lobatto points, the shared ends once.
    let mut nodes = Vec::with_capacity((edges.len() - 1) * DEGREE + 1);
    for w in edges.windows(2) {
        let (a, b) = (w[0], w[1]);
        for x in &points[..DEGREE] {
            nodes.push(a + 0.5 * (x + 1.0) * (b - a));
        }
    }
    if let Some(last) = edges.last() {
        nodes.push(*last);
    }
    let evals = Cell::new(0usize);
    let forcing = |t: f64, p: &mut DVector<f64>| {
        evals.set(evals.get() + 1);
        let jet = problem.reference.jet(t, order);
        p.copy_from_slice(&jet.as_slice()[..=r]);
    };
    let rest = |c: f64| {
        let mut p = DVector::zeros(r + 1);
        p[0] = c;
        p
    };
    let (zs, zu) = modal.sweeps_through(
        &input,
        &nodes,
        &forcing,
        &rest(c0),
        &rest(c1),
        (t0, tf, span),
    );
    // The split's coordinates of w - w0: the modal ones less those of w0.
    let ns = s0.len();
    let z_at = |k: usize| {
        OVector::<f64, S::Internal>::from_fn_generic(dim, U1, |i, _| {
            if i < ns {
                zs[k][i] - s0[i]
            } else {
                zu[k][i - ns] - u0[i - ns]
            }
        })
    };
    let pieces = edges.len() - 1;
    let mut values = Vec::with_capacity(pieces * (DEGREE + 1));
    for k in 0..pieces {
        for j in 0..=DEGREE {
            values.push(z_at(k * DEGREE + j));
        }
    }
    let dense = Arc::new(ChebDense::new(
        edges,
        points,
        barycentric_weights(DEGREE),
        values,
    ));
    let half = |dense: Arc<ChebDense<S::Internal>>| Half {
        dense: HalfDense::Modal(dense),
        outside: OVector::<f64, S::Internal>::zeros_generic(dim, U1),
    };
    Ok(Outcome {
        stable: half(dense.clone()),
        unstable: half(dense),
        changes: Vec::new(),
        termination: Termination::Linear,
        stats: Stats {
            rhs_evals: evals.get(),
            accepted: pieces,
            ..Stats::default()
        },
    })
}

/// The closed-form solution ([`Polynomial`]) when the reference is a polynomial of known degree
/// on each piece of its transition and the particular solution is well conditioned (`None`
/// otherwise: the quadrature then solves it).
fn closed_form<S, R>(
    problem: &PicardProblem<'_, S, R>,
    modal: &Modal,
    input: &DMatrix<f64>,
    r: usize,
    s0: &DVector<f64>,
    u0: &DVector<f64>,
) -> Option<Polynomial>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let reference = problem.reference;
    let degree = reference.polynomial_degree()?;
    if r + degree > crate::system::MAX_ORDER {
        return None;
    }
    let (t0, tf) = reference.transition();
    if tf <= t0 {
        return None;
    }
    let mut edges = vec![t0];
    edges.extend(
        reference
            .breakpoints(degree)
            .into_iter()
            .filter(|b| *b > t0 && *b < tf),
    );
    edges.push(tf);
    edges.dedup();
    let derivs = |t: f64, out: &mut [DVector<f64>]| {
        let jet = reference.jet(t, r + out.len() - 1);
        for (k, o) in out.iter_mut().enumerate() {
            for j in 0..=r {
                o[j] = jet.d(k + j);
            }
        }
    };
    let (c0, c1) = reference.rest();
    let rest = |c: f64| {
        let mut p = DVector::zeros(r + 1);
        p[0] = c;
        p
    };
    let mut offset = DVector::zeros(s0.len() + u0.len());
    offset.rows_mut(0, s0.len()).copy_from(s0);
    offset.rows_mut(s0.len(), u0.len()).copy_from(u0);
    Polynomial::new(
        modal,
        input,
        edges,
        degree,
        &derivs,
        &rest(c0),
        &rest(c1),
        offset,
    )
}
