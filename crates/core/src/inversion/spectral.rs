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
//! (the boundary conditions of the exact method, [`Method::Exact`](super::Method::Exact)), with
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

use super::observer::report;
use super::problem::PicardProblem;
use super::solver::anderson_coefficients;
use super::{InversionError, InversionOptions, IterationInfo, Observer, Termination};
use crate::integrate::next_toward;
use crate::linalg::chebyshev::{
    barycentric_weights, coefficient, cos_table, differentiation_matrix, interpolation_row,
    lobatto_points,
};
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

/// The highest degree of the pieces' polynomials.
const MAX_DEGREE: usize = 32;

/// The degree of the pieces' polynomials at relative tolerance `rtol`.
fn degree_for(rtol: f64) -> usize {
    ((1.6 * (1.0 / rtol).log10()).round() as usize).clamp(8, MAX_DEGREE)
}

/// The dense output of the spectral method: on each piece `[e_k, e_{k+1}]` of the window the
/// polynomial through the nodal values (all components of `z`), evaluated by the barycentric
/// formula.
#[derive(Debug, Clone)]
pub(crate) struct ChebDense<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    edges: Vec<f64>,
    points: Vec<f64>,
    weights: Vec<f64>,
    /// Piece-major: the value at node `j` of piece `k` is `values[k (n + 1) + j]`.
    values: Vec<OVector<f64, D>>,
}

impl<D: Dim> ChebDense<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Number of pieces.
    pub(crate) fn len(&self) -> usize {
        self.edges.len() - 1
    }

    /// The largest `|z_i|`, `i in range`, over the nodes.
    pub(crate) fn max_abs(&self, range: std::ops::Range<usize>) -> f64 {
        self.values.iter().fold(0.0f64, |m, z| {
            range.clone().fold(m, |m, i| m.max(z[i].abs()))
        })
    }

    /// `z(t)`, `None` outside the window; `hint` is the piece of the last lookup.
    #[inline]
    pub(crate) fn get_hint(&self, t: f64, hint: &mut usize) -> Option<OVector<f64, D>> {
        let pieces = self.len();
        if !(t >= self.edges[0] && t <= self.edges[pieces]) {
            return None;
        }
        let mut k = (*hint).min(pieces - 1);
        while k > 0 && t < self.edges[k] {
            k -= 1;
        }
        while k + 1 < pieces && t > self.edges[k + 1] {
            k += 1;
        }
        *hint = k;
        let (a, b) = (self.edges[k], self.edges[k + 1]);
        let x = ((2.0 * t - a - b) / (b - a)).clamp(-1.0, 1.0);
        let n1 = self.points.len();
        let values = &self.values[k * n1..(k + 1) * n1];
        let mut row = [0.0f64; MAX_DEGREE + 1];
        let row = &mut row[..n1];
        interpolation_row(x, &self.points, &self.weights, row);
        let mut out = values[0].clone() * row[0];
        for (v, &c) in values.iter().zip(row.iter()).skip(1) {
            out.axpy(c, v, 1.0);
        }
        Some(out)
    }
}

/// The linear solver of one piece length: the LU factors of the stable and the unstable
/// collocation systems.
struct PieceSolver {
    length: f64,
    stable: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    unstable: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
}

/// The discretisation: the pieces' edges and the reference differentiation matrix.
struct Mesh {
    edges: Vec<f64>,
    n: usize,
    points: Vec<f64>,
    weights: Vec<f64>,
    /// Row-major `(n + 1) x (n + 1)` on `[-1, 1]`.
    d: Vec<f64>,
    /// `cos(r pi / n)`, `r = 0..2n` (the Chebyshev coefficients).
    cosines: Vec<f64>,
}

impl Mesh {
    fn new(edges: Vec<f64>, n: usize) -> Self {
        let points = lobatto_points(n);
        let weights = barycentric_weights(n);
        let d = differentiation_matrix(&points, &weights);
        Self {
            edges,
            n,
            points,
            weights,
            d,
            cosines: cos_table(n),
        }
    }

    fn pieces(&self) -> usize {
        self.edges.len() - 1
    }

    fn nodes(&self) -> usize {
        self.pieces() * (self.n + 1)
    }

    /// The time of node `j` of piece `k`, and the time to evaluate the reference at (one ulp
    /// inside the piece at its ends, so that a jump of the reference at an edge is read from
    /// the piece's own side).
    fn node_time(&self, k: usize, j: usize) -> (f64, f64) {
        let (a, b) = (self.edges[k], self.edges[k + 1]);
        if j == 0 {
            (a, next_toward(a, 1.0))
        } else if j == self.n {
            (b, next_toward(b, -1.0))
        } else {
            let t = 0.5 * (a + b) + 0.5 * (b - a) * self.points[j];
            (t, t)
        }
    }
}

/// What the spectral iteration returns.
pub(crate) struct SpectralSolution<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    pub(crate) dense: ChebDense<D>,
    pub(crate) changes: Vec<f64>,
    pub(crate) termination: Termination,
    pub(crate) rhs_evals: usize,
    pub(crate) nodes: usize,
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
) -> Result<SpectralSolution<S::Internal>, InversionError>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    let run = Spectral::new(problem, opts)?;
    run.iterate(opts, observer)
}

/// The spectral iteration's fixed data.
struct Spectral<'p, 'a, S: NormalForm, R: ?Sized>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    problem: &'p PicardProblem<'a, S, R>,
    ns: usize,
    nw: usize,
    /// The block-diagonal modal form `L` (the couplings between the halves are left in `g`).
    lam: OMatrix<f64, S::Internal, S::Internal>,
    lam_s: DMatrix<f64>,
    lam_u: DMatrix<f64>,
    /// `z2(t_end) = K z1(t_end) + k0`.
    end: (DMatrix<f64>, DVector<f64>),
    mesh: Mesh,
    solvers: Vec<PieceSolver>,
    /// The index into `solvers` of each piece.
    piece_solver: Vec<usize>,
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
        let mut run = Self {
            problem,
            ns,
            nw,
            lam,
            lam_s: split.stable_block(),
            lam_u: split.unstable_block(),
            end,
            mesh: Mesh::new(edges, degree_for(opts.rtol)),
            solvers: Vec::new(),
            piece_solver: Vec::new(),
        };
        run.factor();
        Ok(run)
    }

    /// Factor the collocation systems of every distinct piece length (keeping those of the
    /// lengths already factored).
    fn factor(&mut self) {
        let n = self.mesh.n;
        let n1 = n + 1;
        let mut old = std::mem::take(&mut self.solvers);
        let mut solvers: Vec<PieceSolver> = Vec::new();
        for k in 0..self.mesh.pieces() {
            let length = self.mesh.edges[k + 1] - self.mesh.edges[k];
            if solvers.iter().any(|s| s.length == length) {
                continue;
            }
            if let Some(i) = old.iter().position(|s| s.length == length) {
                solvers.push(old.swap_remove(i));
                continue;
            }
            let scale = 2.0 / length;
            let system = |lam: &DMatrix<f64>, rows: std::ops::Range<usize>| {
                let h = lam.nrows();
                if h == 0 {
                    return None;
                }
                let size = n * h;
                let first = rows.start;
                let mut m = DMatrix::<f64>::zeros(size, size);
                for j in rows.clone() {
                    for mm in rows.clone() {
                        let djm = scale * self.mesh.d[j * n1 + mm];
                        for i in 0..h {
                            m[((j - first) * h + i, (mm - first) * h + i)] += djm;
                        }
                    }
                    for i in 0..h {
                        for l in 0..h {
                            m[((j - first) * h + i, (j - first) * h + l)] -= lam[(i, l)];
                        }
                    }
                }
                Some(m.lu())
            };
            solvers.push(PieceSolver {
                length,
                stable: system(&self.lam_s, 1..n1),
                unstable: system(&self.lam_u, 0..n),
            });
        }
        self.piece_solver = (0..self.mesh.pieces())
            .map(|k| {
                let length = self.mesh.edges[k + 1] - self.mesh.edges[k];
                solvers
                    .iter()
                    .position(|s| s.length == length)
                    .unwrap_or_default()
            })
            .collect();
        self.solvers = solvers;
    }

    /// The factorisations of piece `k` (every piece's length was factored by [`Self::factor`]).
    fn solver(&self, k: usize) -> &PieceSolver {
        &self.solvers[self.piece_solver[k]]
    }

    /// `g(t, z)` at every node, for the nodal values `x` (layout: node-major, `nw` per node).
    fn residual(&self, iteration: usize, x: &[f64], g: &mut [f64]) -> Result<(), InversionError> {
        let p = self.problem;
        let dim = p.w0.shape_generic().0;
        let nw = self.nw;
        let n1 = self.mesh.n + 1;
        for k in 0..self.mesh.pieces() {
            for j in 0..n1 {
                let base = (k * n1 + j) * nw;
                let z = OVector::<f64, S::Internal>::from_fn_generic(dim, U1, |i, _| x[base + i]);
                let w = &p.w0 + &p.split0.t * &z;
                let (_, te) = self.mesh.node_time(k, j);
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

    /// The solution of the linear problem `z' = L z + g` with the boundary conditions, at the
    /// nodes (same layout as `g`).
    fn linear_solve(&self, g: &[f64], y: &mut [f64]) {
        let (ns, nw, n) = (self.ns, self.nw, self.mesh.n);
        let nu = nw - ns;
        let n1 = n + 1;
        let pieces = self.mesh.pieces();
        let at = |k: usize, j: usize, i: usize| (k * n1 + j) * nw + i;
        // The stable part, forward from z1(t_start) = 0.
        if ns > 0 {
            let mut v0 = vec![0.0; ns];
            for k in 0..pieces {
                let solver = self.solver(k);
                let scale = 2.0 / solver.length;
                let mut rhs = DVector::<f64>::zeros(n * ns);
                for j in 1..n1 {
                    let d0 = scale * self.mesh.d[j * n1];
                    for i in 0..ns {
                        rhs[(j - 1) * ns + i] = g[at(k, j, i)] - d0 * v0[i];
                    }
                }
                for i in 0..ns {
                    y[at(k, 0, i)] = v0[i];
                }
                if let Some(lu) = &solver.stable {
                    if lu.solve_mut(&mut rhs) {
                        for j in 1..n1 {
                            for i in 0..ns {
                                y[at(k, j, i)] = rhs[(j - 1) * ns + i];
                            }
                        }
                    } else {
                        y[at(k, 1, 0)..at(k, n, ns)].fill(f64::NAN);
                    }
                }
                for i in 0..ns {
                    v0[i] = y[at(k, n, i)];
                }
            }
        }
        // The unstable part, backward from z2(t_end) = K z1(t_end) + k0.
        if nu > 0 {
            let z1_end = DVector::from_fn(ns, |i, _| y[at(pieces - 1, n, i)]);
            let mut vn: Vec<f64> = (&self.end.0 * z1_end + &self.end.1)
                .iter()
                .copied()
                .collect();
            for k in (0..pieces).rev() {
                let solver = self.solver(k);
                let scale = 2.0 / solver.length;
                let mut rhs = DVector::<f64>::zeros(n * nu);
                for j in 0..n {
                    let dn = scale * self.mesh.d[j * n1 + n];
                    for i in 0..nu {
                        rhs[j * nu + i] = g[at(k, j, ns + i)] - dn * vn[i];
                    }
                }
                for i in 0..nu {
                    y[at(k, n, ns + i)] = vn[i];
                }
                let solved = solver
                    .unstable
                    .as_ref()
                    .is_some_and(|lu| lu.solve_mut(&mut rhs));
                for j in 0..n {
                    for i in 0..nu {
                        y[at(k, j, ns + i)] = if solved { rhs[j * nu + i] } else { f64::NAN };
                    }
                }
                for i in 0..nu {
                    vn[i] = y[at(k, 0, ns + i)];
                }
            }
        }
    }

    /// The pieces whose polynomials do not resolve `threshold`: the two highest Chebyshev
    /// coefficients of some component above it. Returns the worst such tail too.
    fn unresolved(&self, y: &[f64], threshold: f64) -> (Vec<usize>, f64, f64) {
        let (nw, n) = (self.nw, self.mesh.n);
        let n1 = n + 1;
        let mut bad = Vec::new();
        let (mut worst, mut worst_t) = (0.0f64, self.mesh.edges[0]);
        for k in 0..self.mesh.pieces() {
            let mut tail = 0.0f64;
            for i in 0..nw {
                for c in [n - 1, n] {
                    let a = coefficient(c, n, &self.mesh.cosines, |j| y[(k * n1 + j) * nw + i]);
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
                worst_t = 0.5 * (self.mesh.edges[k] + self.mesh.edges[k + 1]);
            }
        }
        (bad, worst, worst_t)
    }

    /// The dense output of nodal values `y` on the current mesh.
    fn dense(&self, y: &[f64]) -> ChebDense<S::Internal> {
        let dim = self.problem.w0.shape_generic().0;
        let nw = self.nw;
        ChebDense {
            edges: self.mesh.edges.clone(),
            points: self.mesh.points.clone(),
            weights: self.mesh.weights.clone(),
            values: (0..self.mesh.nodes())
                .map(|m| {
                    OVector::<f64, S::Internal>::from_fn_generic(dim, U1, |i, _| y[m * nw + i])
                })
                .collect(),
        }
    }

    /// Halve the pieces `bad` and return `y` interpolated onto the new mesh; `None` (mesh
    /// unchanged) when a piece is too short to halve in floating point.
    fn refine(&mut self, y: &[f64], bad: &[usize]) -> Option<Vec<f64>> {
        let old = self.dense(y);
        let mut edges = Vec::with_capacity(self.mesh.edges.len() + bad.len());
        for k in 0..self.mesh.pieces() {
            let (a, b) = (self.mesh.edges[k], self.mesh.edges[k + 1]);
            edges.push(a);
            if bad.binary_search(&k).is_ok() {
                let mid = 0.5 * (a + b);
                if !(mid > a && mid < b) {
                    return None;
                }
                edges.push(mid);
            }
        }
        edges.push(*self.mesh.edges.last().unwrap_or(&0.0));
        self.mesh = Mesh::new(edges, self.mesh.n);
        self.factor();
        let nw = self.nw;
        let n1 = self.mesh.n + 1;
        let mut x = vec![0.0; self.mesh.nodes() * nw];
        let mut hint = 0;
        for k in 0..self.mesh.pieces() {
            for j in 0..n1 {
                let (t, _) = self.mesh.node_time(k, j);
                if let Some(z) = old.get_hint(t, &mut hint) {
                    for i in 0..nw {
                        x[(k * n1 + j) * nw + i] = z[i];
                    }
                }
            }
        }
        Some(x)
    }

    fn iterate(
        mut self,
        opts: &InversionOptions,
        observer: &mut dyn Observer,
    ) -> Result<SpectralSolution<S::Internal>, InversionError> {
        let problem = self.problem;
        let depth = opts.anderson;
        let mut x = vec![0.0; self.mesh.nodes() * self.nw];
        let mut g = x.clone();
        let mut outputs: Vec<Vec<f64>> = Vec::new();
        let mut residuals: Vec<Vec<f64>> = Vec::new();
        let mut changes = Vec::new();
        let mut rhs_evals = 0usize;
        let mut last_change = f64::INFINITY;
        let mut termination = Termination::IterationCap;
        let (mut stagnant, mut growing) = (0usize, 0usize);
        let mut latest: Vec<f64> = x.clone();
        let mut checked = false;
        let mut last_threshold = problem.tol;
        for iteration in 1..=opts.max_iterations {
            g.resize(x.len(), 0.0);
            self.residual(iteration, &x, &mut g)?;
            rhs_evals += self.mesh.nodes();
            let mut y = vec![0.0; x.len()];
            self.linear_solve(&g, &mut y);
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
            let previous = last_change;
            changes.push(change);
            last_change = change;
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
                (opts.rtol * size).max(10.0 * self.mesh.n as f64 * f64::EPSILON * size);
            last_threshold = threshold;
            if change > previous {
                outputs.clear();
                residuals.clear();
            }
            latest.clone_from(&y);
            outputs.push(y);
            residuals.push(f);
            while outputs.len() > depth + 1 {
                outputs.remove(0);
                residuals.remove(0);
            }
            let coeffs = anderson_coefficients(&residuals);
            x.iter_mut().for_each(|v| *v = 0.0);
            for (c, out) in coeffs.iter().zip(&outputs) {
                x.iter_mut().zip(out).for_each(|(v, o)| *v += c * o);
            }
            // A noise floor only at round-off: a slow but steady contraction above it goes on.
            if change > threshold && change >= 0.5 * previous && change <= 1e3 * roundoff {
                stagnant += 1;
            } else {
                stagnant = 0;
            }
            if iteration > 1 && change > previous && change > threshold && change > 1e3 * roundoff {
                growing += 1;
            } else {
                growing = 0;
            }
            report(
                observer,
                IterationInfo {
                    iteration,
                    change,
                    rhs_evals,
                },
            )?;
            if !change.is_finite() || change > problem.bound {
                return Err(InversionError::Diverged {
                    iteration,
                    change,
                    reason: format!(
                        "change {change:e} exceeds the divergence bound {:e} (divergence_bound x max(1, |height|)): the nonlinearity is too strong for the spectral method's linearised iteration (the exact method integrates it)",
                        problem.bound
                    ),
                });
            }
            if growing >= 2 {
                return Err(InversionError::Diverged {
                    iteration,
                    change,
                    reason: format!(
                        "the change grew for two iterations in a row ({:e} -> {previous:e} -> {change:e}): the spectral method's linearised iteration does not contract (the exact method integrates the nonlinearity)",
                        changes[changes.len() - 3]
                    ),
                });
            }
            let done = if change <= threshold {
                Some(Termination::Converged)
            } else if stagnant >= 2 {
                Some(Termination::NoiseFloor)
            } else {
                None
            };
            // The resolution is checked as soon as the solution's shape has settled (its change
            // below SETTLED of its size: a refinement then wastes few iterations on the coarse
            // mesh), once per mesh, and again at convergence.
            let settled = !checked && change <= SETTLED * scale;
            if done.is_some() || settled {
                checked = true;
                let (bad, worst, at) = self.unresolved(&latest, resolution);
                if bad.is_empty() {
                    if let Some(reason) = done {
                        termination = reason;
                        break;
                    }
                    continue;
                }
                let refined = if self.mesh.pieces() + bad.len() > MAX_PIECES {
                    None
                } else {
                    self.refine(&latest, &bad)
                };
                let Some(refined) = refined else {
                    return Err(InversionError::Unresolved {
                        pieces: self.mesh.pieces(),
                        tail: worst,
                        at,
                        threshold: resolution,
                    });
                };
                // Resume on the refined mesh from the interpolated solution.
                x = refined;
                latest.clone_from(&x);
                outputs.clear();
                residuals.clear();
                last_change = f64::INFINITY;
                stagnant = 0;
                growing = 0;
                checked = false;
            }
        }
        if termination == Termination::IterationCap && !opts.accept_unconverged {
            return Err(InversionError::IterationCap {
                iterations: changes.len(),
                change: last_change,
                tol: last_threshold,
            });
        }
        Ok(SpectralSolution {
            dense: self.dense(&latest),
            changes,
            termination,
            rhs_evals,
            nodes: self.mesh.nodes(),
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
