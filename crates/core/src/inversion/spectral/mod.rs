//! The spectral method ([`Method::Spectral`](super::Method::Spectral)): the boundary value
//! problem (19)-(20) on the window, by piecewise Chebyshev collocation, iterated with the
//! linearised zero dynamics as the preconditioner.
//!
//! In the split coordinates `w = w* + T z` of (24) the reference dynamics (16) read
//! `z' = L z + g(t, z)` with `L` the block-diagonal modal form of the linearisation at the start
//! output and `g(t, z) = T^{-1} p(w* + T z, y_d(t)) - L z` everything else (the nonlinearity and
//! the reference). The iteration is the paper's, with the sweeps replaced by the exact solution
//! of the *linear* problem for the current `g`:
//!
//! ```text
//! z_{k+1}' = L z_{k+1} + g(t, z_k),   z1(t_start) = 0,   z2(t_end) = K z1(t_end) + k0,
//! ```
//!
//! (the boundary conditions of the exact method, [`Method::Exact`](super::Method::Exact); a
//! receding horizon's block starts from a given `z1(t_start)` instead), with
//! Anderson mixing of depth `anderson` over the nodal values. On each piece of the window (the
//! window is cut at every breakpoint of the reference and into pieces of at most `6 / |lambda|`
//! for the fastest zero-dynamics eigenvalue) the solution is the polynomial through its values
//! at `n + 1` Chebyshev-Lobatto points; the stable part is collocated at all points but the
//! piece's first (whose value the previous piece gives), the unstable part at all but its last.
//! On a piece that is `h` long this is one dense `n n_s x n n_s` (and `n n_u x n n_u`) linear
//! system per piece length, factored once: an iteration costs one evaluation of the reference
//! dynamics per node and a few small triangular solves.
//!
//! The iteration stops when the largest change of a nodal value is below
//! `min(tol, rtol s)` with `s = max(|z|, min(|height|, 1))` (never below the round-off,
//! `100 eps s`): the discretisation resolves `rtol`, so the iteration is driven to that level
//! too; a noise floor is declared only at round-off, so a slow contraction goes on (to the
//! iteration cap if need be). The solution is checked piece by piece once its change is below 1 %
//! of its size (once per mesh) and again at convergence: where the two highest Chebyshev
//! coefficients of a component exceed `rtol s` (not `tol`), the piece is halved and the
//! iteration resumes from the interpolated solution. The degree `n` follows
//! `rtol`: 16 at the default `1e-10` (between 8 and 32).
//!
//! It converges where the nonlinearity is a small perturbation of the linearised dichotomy
//! (the cart-pole's zero dynamics: a contraction of about 3e-3 per iteration); where it does not,
//! the change grows and the iteration reports a divergence (or reaches the iteration cap): the exact method's sweeps, which
//! integrate each half's own nonlinearity, are the robust choice there.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OMatrix, OVector, U1};

mod collocation;

use collocation::{Collocation, Mesh};

use super::anderson::Mixer;
use super::assemble::Outcome;
use super::cheb_dense::{ChebDense, MAX_DEGREE};
use super::error::InversionError;
use super::monitor::{Iteration, Monitor, Termination, Thresholds};
use super::observer::Observer;
use super::options::InversionOptions;
use super::problem::PicardProblem;
use super::solution::{Half, HalfDense};
use crate::integrate::Stats;
use crate::linalg::chebyshev::coefficient;
use crate::reference::Reference;
use crate::system::{NormalForm, SystemError, MAX_ORDER};

/// The most pieces the refinement may create before it gives up.
pub const MAX_PIECES: usize = 100_000;

/// The longest initial piece, in units of `1 / |lambda|_max` (the fastest zero-dynamics
/// eigenvalue): `e^6` of growth or decay per piece, whose Chebyshev coefficients fall below
/// 1e-10 by degree 16; the refinement halves the pieces that need more (measured: 4 needs
/// 35 % more evaluations on the cart-pole and the robot for the same error, 8 misses the
/// error by more).
const PIECE_RATE: f64 = 6.0;

/// The relative change below which the iterate's shape counts as settled, so that its
/// resolution can be checked before convergence.
const SETTLED: f64 = 1e-2;

/// The degree of the pieces' polynomials at relative tolerance `rtol`.
fn degree_for(rtol: f64) -> usize {
    ((1.6 * (1.0 / rtol).log10()).round() as usize).clamp(8, MAX_DEGREE)
}

/// What the spectral iteration returns.
struct SpectralSolution<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    dense: ChebDense<D>,
    changes: Vec<f64>,
    termination: Termination,
    rhs_evals: usize,
    nodes: usize,
}

/// The spectral iteration on `problem`'s window (see the [module docs](self)).
///
/// # Errors
/// [`InversionError::Diverged`], [`InversionError::IterationCap`] (unless
/// `accept_unconverged`), [`InversionError::Cancelled`], [`InversionError::System`] for a
/// failed evaluation of the reference dynamics, [`InversionError::Unresolved`] when the
/// refinement reaches [`MAX_PIECES`].
pub(crate) fn solve<S, R>(
    problem: &PicardProblem<'_, S, R>,
    opts: &InversionOptions,
    observer: &mut dyn Observer,
) -> Result<Outcome<S::Internal>, InversionError>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let run = Spectral::new(problem, opts)?;
    let solution = run.iterate(opts, observer)?;
    // Both halves are the one interpolant (each is read for its own components).
    let half = Half {
        dense: HalfDense::Chebyshev(solution.dense),
        outside: problem.zero_half().outside,
    };
    Ok(Outcome {
        stable: half.clone(),
        unstable: half,
        changes: solution.changes,
        termination: solution.termination,
        stats: Stats {
            rhs_evals: solution.rhs_evals,
            accepted: solution.nodes,
            ..Stats::default()
        },
    })
}

/// The spectral iteration's fixed data.
struct Spectral<'p, 'a, S: NormalForm, R: ?Sized>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    problem: &'p PicardProblem<'a, S, R>,
    nw: usize,
    /// The block-diagonal modal form `L` (the couplings between the halves are left in `g`).
    lam: OMatrix<f64, S::Internal, S::Internal>,
    /// The mesh and the factored linear problem on it.
    colloc: Collocation,
}

impl<'p, 'a, S, R> Spectral<'p, 'a, S, R>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    fn new(
        problem: &'p PicardProblem<'a, S, R>,
        opts: &InversionOptions,
    ) -> Result<Self, InversionError> {
        let split = &problem.split0;
        let ns = split.n_stable;
        let nw = problem.w0.len();
        let lam = OMatrix::<f64, S::Internal, S::Internal>::from_fn_generic(
            problem.w0.shape_generic().0,
            problem.w0.shape_generic().0,
            |i, j| {
                if (i < ns) == (j < ns) {
                    split.modal[(i, j)]
                } else {
                    0.0
                }
            },
        );
        let end = problem.end_map().unwrap_or_else(|| {
            (
                DMatrix::zeros(nw - ns, ns),
                DVector::from_fn(nw - ns, |i, _| problem.z_end[ns + i]),
            )
        });
        // Pieces: the window cut at every breakpoint of the reference, then into equal
        // pieces of at most PIECE_RATE / |lambda|_max.
        let [ta, tb] = problem.window;
        let fastest = problem.fastest;
        let longest = if fastest > 0.0 {
            PIECE_RATE / fastest
        } else {
            tb - ta
        };
        let (t0, tf) = problem.reference.transition();
        let mut cuts: Vec<f64> = problem
            .reference
            .breakpoints(MAX_ORDER)
            .into_iter()
            .chain([t0, tf])
            .filter(|&t| t > ta && t < tb)
            .collect();
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        // Refuse a mesh beyond MAX_PIECES before building it (a fast eigenvalue over a long
        // window, or a reference with very many breakpoints).
        let bounds: Vec<f64> = std::iter::once(ta).chain(cuts).chain([tb]).collect();
        let needed: f64 = bounds
            .windows(2)
            .map(|w| ((w[1] - w[0]) / longest).ceil().max(1.0))
            .sum();
        if needed.is_nan() || needed > MAX_PIECES as f64 {
            return Err(InversionError::TooManyPieces {
                pieces: needed,
                fastest,
                max: MAX_PIECES,
            });
        }
        let mut edges = vec![ta];
        for &end in &bounds[1..] {
            let start = *edges.last().unwrap_or(&ta);
            let count = ((end - start) / longest).ceil().max(1.0) as usize;
            for k in 1..count {
                edges.push(start + (end - start) * k as f64 / count as f64);
            }
            edges.push(end);
        }
        Ok(Self {
            problem,
            nw,
            lam,
            colloc: Collocation::new(
                Mesh::new(edges, degree_for(opts.rtol)),
                ns,
                split.stable_block(),
                split.unstable_block(),
                end,
                problem.start.as_ref(),
            ),
        })
    }

    /// `g(t, z)` at every node, for the nodal values `x` (layout: node-major, `nw` per node).
    fn residual(&self, iteration: usize, x: &[f64], g: &mut [f64]) -> Result<(), InversionError> {
        let p = self.problem;
        let dim = p.w0.shape_generic().0;
        let nw = self.nw;
        let n1 = self.colloc.mesh.n + 1;
        for k in 0..self.colloc.mesh.pieces() {
            for j in 0..n1 {
                let base = (k * n1 + j) * nw;
                let z = OVector::<f64, S::Internal>::from_fn_generic(dim, U1, |i, _| x[base + i]);
                let w = &p.w0 + &p.split0.t * &z;
                let (_, te) = self.colloc.mesh.node_time(k, j);
                let (dw, _) = p
                    .system
                    .internal(&w, &p.reference.jet(te, p.order))
                    .map_err(SystemError::new)?;
                let gz = &p.split0.t_inv * dw - &self.lam * &z;
                for i in 0..nw {
                    if !gz[i].is_finite() {
                        return Err(InversionError::Sweep {
                            iteration,
                            sweep: "collocation",
                            error: crate::integrate::IntegrateError::NonFinite {
                                t: te,
                                index: i,
                                value: gz[i],
                            },
                        });
                    }
                    g[base + i] = gz[i];
                }
            }
        }
        Ok(())
    }

    /// The pieces whose polynomials do not resolve `threshold`: the two highest Chebyshev
    /// coefficients of some component above it. Returns the worst such tail too.
    fn unresolved(&self, y: &[f64], threshold: f64) -> (Vec<usize>, f64, f64) {
        let (nw, n) = (self.nw, self.colloc.mesh.n);
        let n1 = n + 1;
        let mut bad = Vec::new();
        let (mut worst, mut worst_t) = (0.0f64, self.colloc.mesh.edges[0]);
        for k in 0..self.colloc.mesh.pieces() {
            let mut tail = 0.0f64;
            for i in 0..nw {
                for c in [n - 1, n] {
                    let a = coefficient(c, n, &self.colloc.mesh.cosines, |j| {
                        y[(k * n1 + j) * nw + i]
                    });
                    if a.is_nan() || a.abs() > tail {
                        tail = a.abs();
                    }
                }
            }
            if tail.is_nan() || tail > threshold {
                bad.push(k);
            }
            if tail.is_nan() || tail > worst {
                worst = tail;
                worst_t = 0.5 * (self.colloc.mesh.edges[k] + self.colloc.mesh.edges[k + 1]);
            }
        }
        (bad, worst, worst_t)
    }

    /// The dense output of nodal values `y` on the current mesh.
    fn dense(&self, y: &[f64]) -> ChebDense<S::Internal> {
        let dim = self.problem.w0.shape_generic().0;
        let nw = self.nw;
        ChebDense::new(
            self.colloc.mesh.edges.clone(),
            self.colloc.mesh.points.clone(),
            self.colloc.mesh.weights.clone(),
            (0..self.colloc.mesh.nodes())
                .map(|m| {
                    OVector::<f64, S::Internal>::from_fn_generic(dim, U1, |i, _| y[m * nw + i])
                })
                .collect(),
        )
    }

    /// Halve the pieces `bad` and return `y` interpolated onto the new mesh; `None` (mesh
    /// unchanged) when a piece is too short to halve in floating point.
    fn refine(&mut self, y: &[f64], bad: &[usize]) -> Option<Vec<f64>> {
        let old = self.dense(y);
        let mut edges = Vec::with_capacity(self.colloc.mesh.edges.len() + bad.len());
        for k in 0..self.colloc.mesh.pieces() {
            let (a, b) = (self.colloc.mesh.edges[k], self.colloc.mesh.edges[k + 1]);
            edges.push(a);
            if bad.binary_search(&k).is_ok() {
                let mid = 0.5 * (a + b);
                if !(mid > a && mid < b) {
                    return None;
                }
                edges.push(mid);
            }
        }
        edges.push(*self.colloc.mesh.edges.last().unwrap_or(&0.0));
        self.colloc.remesh(edges);
        let nw = self.nw;
        let n1 = self.colloc.mesh.n + 1;
        let mut x = vec![0.0; self.colloc.mesh.nodes() * nw];
        let mut hint = 0;
        for k in 0..self.colloc.mesh.pieces() {
            for j in 0..n1 {
                let (t, _) = self.colloc.mesh.node_time(k, j);
                if let Some(z) = old.get_hint(t, &mut hint) {
                    for i in 0..nw {
                        x[(k * n1 + j) * nw + i] = z[i];
                    }
                }
            }
        }
        Some(x)
    }

    /// The iteration from `z = 0` (see the [module docs](self)).
    fn iterate(
        mut self,
        opts: &InversionOptions,
        observer: &mut dyn Observer,
    ) -> Result<SpectralSolution<S::Internal>, InversionError> {
        let problem = self.problem;
        let mut x = vec![0.0; self.colloc.mesh.nodes() * self.nw];
        let mut g = x.clone();
        let mut mixer: Mixer<Vec<f64>> = Mixer::new(opts.anderson);
        let mut rhs_evals = 0usize;
        let mut monitor = Monitor::new(Iteration::Collocation, problem.bound, problem.tol);
        let mut done = None;
        let mut latest: Vec<f64> = x.clone();
        let mut checked = false;
        for iteration in 1..=opts.max_iterations {
            g.resize(x.len(), 0.0);
            self.residual(iteration, &x, &mut g)?;
            rhs_evals += self.colloc.mesh.nodes();
            let mut y = vec![0.0; x.len()];
            self.colloc.solve(&g, &mut y);
            let mut change = 0.0f64;
            let mut scale = 0.0f64;
            let f: Vec<f64> = y
                .iter()
                .zip(&x)
                .map(|(yi, xi)| {
                    // NaN-propagating maxima (a failed solve must not pass as no change).
                    let d = (yi - xi).abs();
                    if d.is_nan() || d > change {
                        change = d;
                    }
                    if yi.is_nan() || yi.abs() > scale {
                        scale = yi.abs();
                    }
                    yi - xi
                })
                .collect();
            if change.is_nan() {
                change = f64::INFINITY;
            }
            // The iteration's threshold, never below the round-off of the collocation solves;
            // the resolution's is rtol of the size alone (not tol).
            let size = if scale.is_finite() {
                scale.max(problem.small)
            } else {
                problem.small
            };
            let roundoff = 100.0 * f64::EPSILON * size;
            let threshold = problem.tol.min(opts.rtol * size).max(roundoff);
            let resolution =
                (opts.rtol * size).max(10.0 * self.colloc.mesh.n as f64 * f64::EPSILON * size);
            if change > monitor.last_change() {
                mixer.clear(drop);
            }
            latest.clone_from(&y);
            let coeffs = mixer.push(y, f, drop);
            x.iter_mut().for_each(|v| *v = 0.0);
            for (c, out) in coeffs.iter().zip(mixer.outputs()) {
                x.iter_mut().zip(out).for_each(|(v, o)| *v += c * o);
            }
            // A noise floor only at round-off: a slow but steady contraction above it goes on.
            let thresholds = Thresholds {
                tol: threshold,
                full_accuracy: true,
                floor: 1e3 * roundoff,
                noise: 1e3 * roundoff,
            };
            let verdict = monitor.step(iteration, change, thresholds, rhs_evals, observer)?;
            // The resolution is checked as soon as the solution's shape has settled (its change
            // below SETTLED of its size: a refinement then wastes few iterations on the coarse
            // mesh), once per mesh, and again at convergence.
            let settled = !checked && change <= SETTLED * scale;
            if verdict.is_some() || settled {
                checked = true;
                let (bad, worst, at) = self.unresolved(&latest, resolution);
                if bad.is_empty() {
                    if verdict.is_some() {
                        done = verdict;
                        break;
                    }
                    continue;
                }
                let refined = if self.colloc.mesh.pieces() + bad.len() > MAX_PIECES {
                    None
                } else {
                    self.refine(&latest, &bad)
                };
                let Some(refined) = refined else {
                    return Err(InversionError::Unresolved {
                        pieces: self.colloc.mesh.pieces(),
                        tail: worst,
                        at,
                        threshold: resolution,
                    });
                };
                // Resume on the refined mesh from the interpolated solution.
                x = refined;
                latest.clone_from(&x);
                mixer.clear(drop);
                monitor.restart();
                checked = false;
            }
        }
        let (changes, termination) = monitor.finish(done, opts.accept_unconverged)?;
        Ok(SpectralSolution {
            dense: self.dense(&latest),
            changes,
            termination,
            rhs_evals,
            nodes: self.colloc.mesh.nodes(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_follows_the_tolerance() {
        assert_eq!(degree_for(1e-10), 16);
        assert_eq!(degree_for(1e-6), 10);
        assert_eq!(degree_for(1e-2), 8);
        assert_eq!(degree_for(1e-14), 22);
        assert_eq!(degree_for(1e-300), 32);
    }
}
