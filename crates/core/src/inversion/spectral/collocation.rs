//! The linear problem of the spectral method's iteration on a mesh: `z' = L z + g` with the
//! boundary conditions `z1(t_start) = 0`, `z2(t_end) = K z1(t_end) + k0`, collocated on each
//! piece (the stable part at all nodes but the first, the unstable part at all but the last),
//! one LU factorisation per distinct piece length.

use nalgebra::{DMatrix, DVector};

use crate::integrate::next_toward;
use crate::linalg::chebyshev::{
    barycentric_weights, cos_table, differentiation_matrix, lobatto_points,
};

/// The linear solver of one piece length: the LU factors of the stable and the unstable
/// collocation systems.
struct PieceSolver {
    length: f64,
    stable: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    unstable: Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
}

/// The discretisation: the pieces' edges and the reference differentiation matrix.
pub(super) struct Mesh {
    /// The pieces' edges, increasing.
    pub(super) edges: Vec<f64>,
    /// The degree of the pieces' polynomials.
    pub(super) n: usize,
    /// The Chebyshev-Lobatto points on `[-1, 1]`.
    pub(super) points: Vec<f64>,
    /// Their barycentric weights.
    pub(super) weights: Vec<f64>,
    /// Row-major `(n + 1) x (n + 1)` on `[-1, 1]`.
    pub(super) d: Vec<f64>,
    /// `cos(r pi / n)`, `r = 0..2n` (the Chebyshev coefficients).
    pub(super) cosines: Vec<f64>,
}

impl Mesh {
    /// The mesh on the pieces between `edges`, of degree `n`.
    pub(super) fn new(edges: Vec<f64>, n: usize) -> Self {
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

    /// Number of pieces.
    pub(super) fn pieces(&self) -> usize {
        self.edges.len() - 1
    }

    /// Number of nodes (`n + 1` per piece; the shared edges counted twice).
    pub(super) fn nodes(&self) -> usize {
        self.pieces() * (self.n + 1)
    }

    /// The time of node `j` of piece `k`, and the time to evaluate the reference at (one ulp
    /// inside the piece at its ends, so that a jump of the reference at an edge is read from
    /// the piece's own side).
    pub(super) fn node_time(&self, k: usize, j: usize) -> (f64, f64) {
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

/// The collocated linear problem on a mesh, factored.
pub(super) struct Collocation {
    /// The discretisation.
    pub(super) mesh: Mesh,
    ns: usize,
    nw: usize,
    /// The stable and the unstable blocks of `L`.
    lam_s: DMatrix<f64>,
    lam_u: DMatrix<f64>,
    /// `z2(t_end) = K z1(t_end) + k0`.
    end: (DMatrix<f64>, DVector<f64>),
    /// `z1(t_start)` (zero: the rest before the move).
    start: Vec<f64>,
    solvers: Vec<PieceSolver>,
    /// The index into `solvers` of each piece.
    piece_solver: Vec<usize>,
}

impl Collocation {
    /// The problem on `mesh` with `ns` stable coordinates, the blocks `lam_s`, `lam_u` of `L`
    /// and the end condition `end = (K, k0)`, factored; the stable part starts at `start`
    /// (`None`: zero).
    pub(super) fn new(
        mesh: Mesh,
        ns: usize,
        lam_s: DMatrix<f64>,
        lam_u: DMatrix<f64>,
        end: (DMatrix<f64>, DVector<f64>),
        start: Option<&DVector<f64>>,
    ) -> Self {
        let mut run = Self {
            mesh,
            ns,
            nw: ns + lam_u.nrows(),
            lam_s,
            lam_u,
            end,
            start: start.map_or_else(|| vec![0.0; ns], |z| z.iter().copied().collect()),
            solvers: Vec::new(),
            piece_solver: Vec::new(),
        };
        run.factor();
        run
    }

    /// Move to the pieces between `edges` (same degree), factoring the new piece lengths.
    pub(super) fn remesh(&mut self, edges: Vec<f64>) {
        self.mesh = Mesh::new(edges, self.mesh.n);
        self.factor();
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

    /// The solution of the linear problem `z' = L z + g` with the boundary conditions, at the
    /// nodes (same layout as `g`).
    pub(super) fn solve(&self, g: &[f64], y: &mut [f64]) {
        let (ns, nw, n) = (self.ns, self.nw, self.mesh.n);
        let nu = nw - ns;
        let n1 = n + 1;
        let pieces = self.mesh.pieces();
        let at = |k: usize, j: usize, i: usize| (k * n1 + j) * nw + i;
        // The stable part, forward from z1(t_start) (zero, or the start given).
        if ns > 0 {
            let mut v0 = self.start.clone();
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
}
