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
//! numbers) solves them, the linear systems by a banded LU. A piece whose two highest
//! Chebyshev coefficients exceed `rtol` times the solution's size is halved and the problem
//! solved again from the interpolated solution.

use nalgebra::{DMatrix, DVector};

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

    /// The value at `x in [-1, 1]` of the interpolant of `values(j)` (a component).
    pub(crate) fn interpolate(
        &self,
        x: f64,
        row: &mut [f64],
        values: impl Fn(usize) -> f64,
    ) -> f64 {
        interpolation_row(x, &self.points, &self.weights, row);
        row.iter().enumerate().map(|(j, c)| c * values(j)).sum()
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
        DVector::from_fn(dim, |c, _| {
            basis.interpolate(x, row, |j| self.values[(k * n + j) * dim + c])
        })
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
        // One band and right-hand side for every iteration (cleared, not reallocated).
        let mut band = Banded::new(unknowns, (n + 1) * dim + dim, (n + 1) * dim + dim);
        let mut rhs = vec![0.0; unknowns];
        for iteration in 0..self.max_iterations {
            if iteration > 0 {
                band.data.fill(0.0);
                rhs.fill(0.0);
            }
            self.assemble(basis, edges, values, &jets, &mut band, &mut rhs)?;
            let residual = rhs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if !residual.is_finite() {
                return Err(InversionError::Diverged {
                    iteration,
                    change: f64::INFINITY,
                    reason: "the collocation residual is not finite".into(),
                });
            }
            if !band.solve(&mut rhs) {
                return Err(InversionError::Diverged {
                    iteration,
                    change: f64::INFINITY,
                    reason: "the Newton system of the collocation is singular".into(),
                });
            }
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
        band: &mut Banded,
        rhs: &mut [f64],
    ) -> Result<(), InversionError> {
        let dim = self.w0.len();
        let n = basis.degree();
        let pieces = edges.len() - 1;
        let node = |g: usize| DVector::from_column_slice(&values[g * dim..(g + 1) * dim]);
        let ns = self.start_rows.nrows();
        // Start: the stable coordinates of w(ta) - w0* vanish.
        let first = node(0) - &self.w0;
        for i in 0..ns {
            rhs[i] = self.start_rows.row(i).dot(&first.transpose());
            for c in 0..dim {
                band.set(i, c, self.start_rows[(i, c)]);
            }
        }
        let mut row = ns;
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
                        band.add(row + c, (k * n + l) * dim + c, d);
                    }
                    for cc in 0..dim {
                        band.add(row + c, g * dim + cc, -jac[(c, cc)]);
                    }
                    rhs[row + c] = v;
                }
                row += dim;
            }
        }
        let last = (pieces * n) * dim;
        let end = node(pieces * n) - &self.w1;
        for i in 0..self.end_rows.nrows() {
            rhs[row + i] = self.end_rows.row(i).dot(&end.transpose());
            for c in 0..dim {
                band.set(row + i, last + c, self.end_rows[(i, c)]);
            }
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

/// A banded matrix with partial pivoting (LAPACK's `gbtrf` layout idea, dense rows of width
/// `lower + upper + 1` plus room for the fill-in of the row exchanges).
struct Banded {
    n: usize,
    lower: usize,
    /// Columns `i - lower ..= i + upper + lower` of row `i` (the extra `lower` for fill-in).
    width: usize,
    data: Vec<f64>,
}

impl Banded {
    fn new(n: usize, lower: usize, upper: usize) -> Self {
        let width = 2 * lower + upper + 1;
        Self {
            n,
            lower,
            width,
            data: vec![0.0; n * width],
        }
    }

    /// The storage index of `(i, j)`; `None` outside the band.
    #[inline]
    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let off = j as isize - i as isize + self.lower as isize;
        (off >= 0 && (off as usize) < self.width).then(|| i * self.width + off as usize)
    }

    fn set(&mut self, i: usize, j: usize, v: f64) {
        if let Some(k) = self.index(i, j) {
            self.data[k] = v;
        }
    }

    fn add(&mut self, i: usize, j: usize, v: f64) {
        if let Some(k) = self.index(i, j) {
            self.data[k] += v;
        }
    }

    /// Solve in place by Gaussian elimination with partial pivoting within the band; `false`
    /// for a zero pivot. Row `i` stores columns `i - lower ..` contiguously, so the rows an
    /// elimination step touches are contiguous slices (`axpy`s the compiler vectorises).
    fn solve(&mut self, b: &mut [f64]) -> bool {
        let (n, lower, width) = (self.n, self.lower, self.width);
        for col in 0..n {
            let last = (col + lower).min(n - 1);
            // (r, j) is at r * width + j + lower - r; every index below stays in row r's band
            // (r - lower <= col <= j <= right <= r + width - lower - 1).
            let mut piv = col;
            let mut best = self.data[col * width + lower].abs();
            for r in col + 1..=last {
                let v = self.data[r * width + col + lower - r].abs();
                if v > best {
                    best = v;
                    piv = r;
                }
            }
            if !(best.is_finite() && best > 0.0) {
                return false;
            }
            let right = (col + width - lower - 1).min(n - 1);
            let len = right - col + 1;
            if piv != col {
                for j in col..=right {
                    self.data
                        .swap(col * width + j + lower - col, piv * width + j + lower - piv);
                }
                b.swap(col, piv);
            }
            let (head, tail) = self.data.split_at_mut((col + 1) * width);
            let pivot_row = &head[col * width + lower..col * width + lower + len];
            let p = pivot_row[0];
            for r in col + 1..=last {
                let start = (r - col - 1) * width + col + lower - r;
                let row = &mut tail[start..start + len];
                let f = row[0] / p;
                if f == 0.0 {
                    continue;
                }
                for (x, y) in row.iter_mut().zip(pivot_row) {
                    *x -= f * y;
                }
                b[r] -= f * b[col];
            }
        }
        for col in (0..n).rev() {
            let right = (col + width - lower - 1).min(n - 1);
            let row = &self.data[col * width + lower..col * width + lower + right - col + 1];
            let v = row[1..]
                .iter()
                .zip(&b[col + 1..=right])
                .fold(b[col], |v, (a, x)| v - a * x);
            b[col] = v / row[0];
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn banded_solve_matches_dense() {
        // A random banded system with row exchanges.
        let n = 40;
        let (lower, upper) = (3, 4);
        let mut band = Banded::new(n, lower, upper);
        let mut dense = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(lower)..=(i + upper).min(n - 1) {
                let v = ((i * 31 + j * 17) as f64).sin() + if i == j { 0.1 } else { 0.0 };
                band.set(i, j, v);
                dense[(i, j)] = v;
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let mut x = b.clone();
        assert!(band.solve(&mut x));
        let r = &dense * DVector::from_vec(x) - DVector::from_vec(b);
        assert!(r.amax() < 1e-10, "{}", r.amax());
    }
}
