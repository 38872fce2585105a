//! The boundary value problem (19)-(20) of a plant with several outputs, on the window, by
//! piecewise Chebyshev collocation solved with Newton's method.
//!
//! The window is cut at every transition end and breakpoint of the references, and into pieces
//! of at most `3 / |lambda|max` (the fastest zero-dynamics eigenvalue at either rest). On each
//! piece the internal state is the polynomial of degree `N` through its values at the `N + 1`
//! Chebyshev-Lobatto points (neighbouring pieces share their end values); the reference
//! dynamics `w' = p(w, jets(t))` are collocated at every point but the piece's first. With the
//! boundary conditions (20) on the linearised manifolds, the stable coordinates at the start
//! rest zero at the window's start and the unstable ones at the end rest zero at its end, the
//! equations are as many as the unknowns; Newton's method with the exact Jacobian (dual
//! numbers) solves them, each linear system condensed piece by piece onto the pieces' end values
//! (`blocks.rs`). A piece whose two highest
//! Chebyshev coefficients exceed `rtol` times the solution's size is halved and the problem
//! solved again from the interpolated solution.

use nalgebra::{DMatrix, DVector};

use super::blocks::Blocks;
use crate::inversion::InversionError;
use crate::linalg::chebyshev::{
    barycentric_weights, coefficient, cos_table, differentiation_matrix, interpolation_row,
    lobatto_points,
};
use crate::reference::Reference;
use crate::system::{vector_internal_with_jacobian, Jet, SystemError, VectorNormalForm};

/// The polynomial degree on each piece.
pub(crate) const DEGREE: usize = 16;

/// The most unknowns of one Newton system.
pub const MAX_UNKNOWNS: usize = 200_000;

/// The most halvings of the mesh.
const MAX_REFINEMENTS: usize = 12;

/// The Lobatto discretisation: points, weights, differentiation matrix on `[-1, 1]`.
#[derive(Debug, Clone)]
pub(crate) struct Basis {
    pub(crate) points: Vec<f64>,
    pub(crate) weights: Vec<f64>,
    diff: Vec<f64>,
    table: Vec<f64>,
}

impl Basis {
    pub(crate) fn new(n: usize) -> Self {
        let points = lobatto_points(n);
        let weights = barycentric_weights(n);
        let diff = differentiation_matrix(&points, &weights);
        Self {
            points,
            weights,
            diff,
            table: cos_table(n),
        }
    }

    pub(crate) fn degree(&self) -> usize {
        self.points.len() - 1
    }
}

/// The inputs of the boundary value problem: the system, its references, the rests and their
/// linearised manifolds.
pub(crate) struct Problem<'a, S, R> {
    pub(crate) system: &'a S,
    pub(crate) refs: &'a [R],
    pub(crate) degrees: Vec<usize>,
    /// The rows of the stable coordinates at the start rest (`n_s x nw`) and `w*` there.
    pub(crate) start_rows: DMatrix<f64>,
    pub(crate) w0: DVector<f64>,
    /// The rows of the unstable coordinates at the end rest (`n_u x nw`) and `w*` there.
    pub(crate) end_rows: DMatrix<f64>,
    pub(crate) w1: DVector<f64>,
    pub(crate) rtol: f64,
    pub(crate) max_iterations: usize,
}

/// The solution on the mesh: the pieces' edges and the values at every node (`G x nw`,
/// `G = pieces N + 1`, row-major).
#[derive(Debug, Clone)]
pub(crate) struct Nodal {
    pub(crate) edges: Vec<f64>,
    pub(crate) values: Vec<f64>,
    pub(crate) dim: usize,
    /// Newton iterations over all meshes.
    pub(crate) iterations: usize,
    /// The largest residual of the last Newton system.
    pub(crate) residual: f64,
}

impl Nodal {
    /// The internal state at `t` inside the mesh.
    pub(crate) fn at(&self, basis: &Basis, t: f64, row: &mut [f64]) -> DVector<f64> {
        let n = basis.degree();
        let pieces = self.edges.len() - 1;
        let k = match self.edges.partition_point(|e| *e <= t) {
            0 => 0,
            i => (i - 1).min(pieces - 1),
        };
        let (a, b) = (self.edges[k], self.edges[k + 1]);
        let x = (2.0 * (t - a) / (b - a) - 1.0).clamp(-1.0, 1.0);
        let dim = self.dim;
        interpolation_row(x, &basis.points, &basis.weights, row);
        let mut out = DVector::zeros(dim);
        let nodes = &self.values[k * n * dim..(k * n + n + 1) * dim];
        for (cj, node) in row.iter().zip(nodes.chunks(dim)) {
            for (o, v) in out.iter_mut().zip(node) {
                *o += cj * v;
            }
        }
        out
    }
}

/// The time of point `j` of the piece `[a, b]`, pulled inside the piece by one ulp at its ends
/// so that the references are evaluated on the piece's own side of a breakpoint.
fn node_time(a: f64, b: f64, x: f64, j: usize, n: usize) -> f64 {
    let t = if j == 0 {
        a
    } else if j == n {
        b
    } else {
        0.5 * (a + b) + 0.5 * (b - a) * x
    };
    if j == 0 {
        next_up(t)
    } else if j == n {
        -next_up(-t)
    } else {
        t
    }
}

/// The next representable number above a finite `x` (`f64::next_up`, stable only since Rust
/// 1.86, above this crate's minimum).
fn next_up(x: f64) -> f64 {
    if !x.is_finite() {
        x
    } else if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

impl<S: VectorNormalForm, R: Reference> Problem<'_, S, R> {
    fn jets(&self, t: f64) -> Vec<Jet> {
        self.refs
            .iter()
            .zip(&self.degrees)
            .map(|(r, &d)| r.jet(t, d))
            .collect()
    }

    /// Solve on the mesh `edges` from the guess `guess(t)`, halving unresolved pieces.
    pub(crate) fn solve(
        &self,
        basis: &Basis,
        mut edges: Vec<f64>,
        guess: impl Fn(f64) -> DVector<f64>,
    ) -> Result<Nodal, InversionError> {
        let dim = self.w0.len();
        let n = basis.degree();
        let mut values = nodes_from(basis, &edges, dim, guess);
        let mut iterations = 0;
        for _ in 0..=MAX_REFINEMENTS {
            let (its, residual) = self.newton(basis, &edges, &mut values)?;
            iterations += its;
            let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let bad = unresolved(basis, &edges, &values, dim, self.rtol * scale);
            if bad.is_empty() {
                return Ok(Nodal {
                    edges,
                    values,
                    dim,
                    iterations,
                    residual,
                });
            }
            let old = Nodal {
                edges: edges.clone(),
                values: values.clone(),
                dim,
                iterations,
                residual,
            };
            let mut refined = Vec::with_capacity(edges.len() + bad.len());
            for k in 0..edges.len() - 1 {
                refined.push(edges[k]);
                if bad.contains(&k) {
                    refined.push(0.5 * (edges[k] + edges[k + 1]));
                }
            }
            refined.push(edges[edges.len() - 1]);
            edges = refined;
            let mut row = vec![0.0; n + 1];
            values = nodes_from(basis, &edges, dim, |t| old.at(basis, t, &mut row));
        }
        let pieces = edges.len() - 1;
        Err(InversionError::CollocationUnresolved {
            pieces,
            unknowns: (pieces * n + 1) * dim,
            max: MAX_UNKNOWNS,
        })
    }

    /// Newton's method on the collocation equations; returns the iterations and the last
    /// residual.
    fn newton(
        &self,
        basis: &Basis,
        edges: &[f64],
        values: &mut [f64],
    ) -> Result<(usize, f64), InversionError> {
        let dim = self.w0.len();
        let n = basis.degree();
        let pieces = edges.len() - 1;
        let unknowns = (pieces * n + 1) * dim;
        if unknowns > MAX_UNKNOWNS {
            return Err(InversionError::CollocationUnresolved {
                pieces,
                unknowns,
                max: MAX_UNKNOWNS,
            });
        }
        // The references at every collocation point, once per mesh.
        let jets: Vec<Vec<Jet>> = (0..pieces)
            .flat_map(|k| (0..=n).map(move |j| (k, j)))
            .map(|(k, j)| self.jets(node_time(edges[k], edges[k + 1], basis.points[j], j, n)))
            .collect();
        let scale = 1.0 + values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut last_step = f64::INFINITY;
        // One system for every iteration (cleared, not reallocated).
        let mut system = Blocks::new(dim, n, pieces, self.start_rows.nrows());
        for iteration in 0..self.max_iterations {
            if iteration > 0 {
                system.clear();
            }
            self.assemble(basis, edges, values, &jets, &mut system)?;
            let residual = system.residual();
            if !residual.is_finite() {
                return Err(InversionError::Diverged {
                    iteration,
                    change: f64::INFINITY,
                    reason: "the collocation residual is not finite".into(),
                });
            }
            let Some(rhs) = system.solve() else {
                return Err(InversionError::Diverged {
                    iteration,
                    change: f64::INFINITY,
                    reason: "the Newton system of the collocation is singular".into(),
                });
            };
            let step = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (v, d) in values.iter_mut().zip(&rhs) {
                *v -= d;
            }
            // Quadratic convergence: stop at the round-off floor of the solution's size.
            if step <= 1e-13 * scale || (step <= 1e-9 * scale && step >= 0.5 * last_step) {
                return Ok((iteration + 1, residual));
            }
            if !step.is_finite() || step > 1e6 * scale {
                return Err(InversionError::Diverged {
                    iteration,
                    change: step,
                    reason: "Newton's method on the collocation equations diverged".into(),
                });
            }
            last_step = step;
        }
        Err(InversionError::IterationCap {
            iterations: self.max_iterations,
            change: last_step,
            tol: 1e-13 * scale,
        })
    }

    /// The collocation equations' residual and Jacobian at `values`.
    #[allow(clippy::needless_range_loop)]
    fn assemble(
        &self,
        basis: &Basis,
        edges: &[f64],
        values: &[f64],
        jets: &[Vec<Jet>],
        system: &mut Blocks,
    ) -> Result<(), InversionError> {
        let dim = self.w0.len();
        let n = basis.degree();
        let pieces = edges.len() - 1;
        let node = |g: usize| DVector::from_column_slice(&values[g * dim..(g + 1) * dim]);
        let ns = self.start_rows.nrows();
        // Start: the stable coordinates of w(ta) - w0* vanish.
        let first = node(0) - &self.w0;
        for i in 0..ns {
            let rhs = self.start_rows.row(i).dot(&first.transpose());
            system.set_start(i, self.start_rows.row(i).iter().copied(), rhs);
        }
        for k in 0..pieces {
            let h = edges[k + 1] - edges[k];
            for j in 1..=n {
                let g = k * n + j;
                let w = node(g);
                let jet = &jets[k * (n + 1) + j];
                let (dw, jac) =
                    vector_internal_with_jacobian(self.system, &w, jet).map_err(wrap)?;
                for c in 0..dim {
                    let mut v = -dw[c];
                    for l in 0..=n {
                        let d = 2.0 / h * basis.diff[j * (n + 1) + l];
                        v += d * values[(k * n + l) * dim + c];
                        system.add(k, (j, c), (l, c), d);
                    }
                    for cc in 0..dim {
                        system.add(k, (j, c), (j, cc), -jac[(c, cc)]);
                    }
                    system.set_rhs(k, (j, c), v);
                }
            }
        }
        let end = node(pieces * n) - &self.w1;
        for i in 0..self.end_rows.nrows() {
            let rhs = self.end_rows.row(i).dot(&end.transpose());
            system.set_end(i, self.end_rows.row(i).iter().copied(), rhs);
        }
        Ok(())
    }
}

fn wrap(e: SystemError) -> InversionError {
    InversionError::System(e)
}

/// The node values `guess(t)` on the mesh `edges`.
fn nodes_from(
    basis: &Basis,
    edges: &[f64],
    dim: usize,
    mut guess: impl FnMut(f64) -> DVector<f64>,
) -> Vec<f64> {
    let n = basis.degree();
    let pieces = edges.len() - 1;
    let mut values = Vec::with_capacity((pieces * n + 1) * dim);
    for k in 0..pieces {
        let (a, b) = (edges[k], edges[k + 1]);
        for j in usize::from(k > 0)..=n {
            let t = if j == 0 {
                a
            } else if j == n {
                b
            } else {
                0.5 * (a + b) + 0.5 * (b - a) * basis.points[j]
            };
            values.extend(guess(t).iter());
        }
    }
    values
}

/// The pieces whose two highest Chebyshev coefficients (of any component) exceed `threshold`.
fn unresolved(
    basis: &Basis,
    edges: &[f64],
    values: &[f64],
    dim: usize,
    threshold: f64,
) -> Vec<usize> {
    let n = basis.degree();
    let floor = threshold.max(f64::MIN_POSITIVE);
    (0..edges.len() - 1)
        .filter(|&k| {
            (0..dim).any(|c| {
                let v = |j: usize| values[(k * n + j) * dim + c];
                let hi = coefficient(n, n, &basis.table, v)
                    .abs()
                    .max(coefficient(n - 1, n, &basis.table, v).abs());
                hi > floor
            })
        })
        .collect()
}
