//! Eigendecomposition of a linearisation into its stable and unstable parts: the linear
//! transformation `(eta, eta') = T (z1, z2)` of (24), with `A_z1 = (T^{-1} A T)_{11}` Hurwitz and
//! `-A_z2 = -(T^{-1} A T)_{22}` Hurwitz.
//!
//! The eigenvectors come from faer's real eigendecomposition (`evd_real`), where a complex pair
//! `lambda = a +- j b` is packed as the two real columns `(Re v, Im v)`: a real basis of its
//! two-dimensional invariant subspace. Stacking the stable bases, then the unstable ones, gives
//! `T`; its inverse's rows are the left projections `z1 = L_s w`, `z2 = L_u w`.
//!
//! A (nearly) repeated eigenvalue has (nearly) parallel eigenvectors, computed only to about
//! `eps |A| / gap`, and a modal form built on them is wrong by about `eps (|A| / gap)^2` (a
//! double zero of a transfer function came out 40 % wrong, silently). When two eigenvalues of
//! one side lie closer than [`CLUSTER_GAP`] times the spectral radius, or the eigenvector
//! basis has a condition number above [`MODAL_CONDITION`] (zeros clustered at the origin,
//! where the spectral radius is the cluster's own spread), the split takes
//! orthonormal bases of the two invariant subspaces instead, from the matrix sign function
//! (Newton's iteration, well conditioned as long as the spectrum stays away from the
//! boundary): `T^{-1} A T` is then block diagonal with one dense block per side
//! ([`Split::blocks`]).

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::{Mat, Par};
use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, OMatrix};
use serde::{Deserialize, Serialize};

/// One eigenvalue `re + j im`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Eigenvalue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// Where stable and unstable eigenvalues part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Boundary {
    /// Continuous time: stable `Re lambda < 0`.
    ImaginaryAxis,
    /// Discrete time: stable `|lambda| < 1`.
    UnitCircle,
}

/// Errors of the splitting layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplitError {
    /// An eigenvalue on (or too near) the imaginary axis: the equilibrium is not hyperbolic and
    /// the stable inverse does not exist.
    #[error(
        "not hyperbolic: eigenvalue {re:.6e} + {im:.6e}j is {}",
        match boundary {
            Boundary::ImaginaryAxis => format!("within {tol:e} x spectral radius of the imaginary axis"),
            Boundary::UnitCircle => format!("within {tol:e} of the unit circle"),
        }
    )]
    NotHyperbolic {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// The tolerance (relative to the spectral radius for the imaginary axis).
        tol: f64,
        /// Where stability changes.
        boundary: Boundary,
    },
    /// The matrix has a non-finite entry.
    #[error("non-finite matrix entry ({row}, {col}) = {value}")]
    NonFinite {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Value.
        value: f64,
    },
    /// The eigendecomposition did not converge.
    #[error("eigendecomposition did not converge")]
    NoConvergence,
    /// The invariant subspaces of clustered eigenvalues could not be computed (the matrix sign
    /// function's iteration, see the module's text).
    #[error(
        "the invariant subspaces of the clustered eigenvalues could not be computed: {reason}"
    )]
    InvariantSubspaces {
        /// What failed, with its numbers.
        reason: String,
    },
    /// The eigenvector matrix is singular (defective matrix).
    #[error("eigenvector matrix is singular (condition number {condition:e})")]
    Defective {
        /// Its 2-norm condition number.
        condition: f64,
    },
    /// An invalid hyperbolicity tolerance.
    #[error("invalid hyperbolicity tolerance {value} (must be finite and in [0, 1))")]
    InvalidTolerance {
        /// The value.
        value: f64,
    },
}

/// The stable/unstable split of an `N x N` matrix `A` (`N` static or known at run time).
#[derive(Debug, Clone, PartialEq)]
pub struct Split<D: Dim>
where
    DefaultAllocator: Allocator<D, D>,
{
    /// The eigenvalues, stable ones first, each group sorted by real part then imaginary part
    /// (a complex pair: `+im` then `-im`): in the order of the columns of `t` for the real
    /// modal form; with one block per side ([`blocks`](Self::blocks)) only the count per side
    /// matches the columns (they are orthonormal bases of the subspaces, not eigenvectors).
    pub eigenvalues: Vec<Eigenvalue>,
    /// `T`: columns are a real basis of the stable subspace, then of the unstable subspace.
    pub t: OMatrix<f64, D, D>,
    /// `T^{-1}`.
    pub t_inv: OMatrix<f64, D, D>,
    /// `T^{-1} A T`, block diagonal with the blocks [`blocks`](Self::blocks) up to round-off:
    /// the real modal form (a `1 x 1` block per real eigenvalue, `[[a, b], [-b, a]]` per
    /// complex pair), or one dense block per side when the eigenvalues cluster.
    pub modal: OMatrix<f64, D, D>,
    /// Dimension of the stable subspace (`z1`).
    pub n_stable: usize,
    /// The condition number of `T`: the 2-norm one, or, for an eigenvector basis whose
    /// Frobenius bound `||T||_F ||T^-1||_F` (at least the 2-norm one, at most `n` times it)
    /// is below [`MODAL_CONDITION`], that bound (no singular value decomposition is needed
    /// to accept such a basis). Reports take the 2-norm one ([`condition_number`]).
    pub condition: f64,
    /// The sizes of the diagonal blocks of [`modal`](Self::modal), in order: 1 per real
    /// eigenvalue and 2 per complex pair in the real modal form; one block per side (its
    /// dimension) when the eigenvalues cluster ([`CLUSTER_GAP`]) and the bases are the
    /// orthonormal ones of the sign function. Blocks never straddle the two sides.
    pub blocks: Vec<usize>,
}

/// Two eigenvalues of one side closer than this times the spectral radius make a cluster:
/// the split then uses orthonormal bases of the invariant subspaces (see the module's text).
/// At this gap a modal basis would lose about `eps / CLUSTER_GAP^2 = 2e-10` of the solution.
pub const CLUSTER_GAP: f64 = 1e-3;

/// Above this condition number of the eigenvector basis the split takes the orthonormal
/// invariant bases as well (a modal basis would lose about `eps cond^2 = 1e-4`).
pub const MODAL_CONDITION: f64 = 1e6;

/// Default relative hyperbolicity tolerance: `|Re lambda| < 1e-8 rho(A)` is an error.
pub const DEFAULT_HYPERBOLICITY_TOL: f64 = 1e-8;

impl<D: Dim> Split<D>
where
    DefaultAllocator: Allocator<D, D>,
{
    /// Split `a`, refusing eigenvalues with `|Re| < tol * rho(a)` (`rho` the spectral radius).
    ///
    /// # Errors
    /// [`SplitError::NotHyperbolic`] naming the eigenvalue; [`SplitError::NonFinite`],
    /// [`SplitError::NoConvergence`], [`SplitError::Defective`], [`SplitError::InvalidTolerance`].
    pub fn new(a: &OMatrix<f64, D, D>, tol: f64) -> Result<Self, SplitError> {
        Self::with_boundary(a, tol, Boundary::ImaginaryAxis)
    }

    /// Split `a` at the unit circle (discrete time: stable `|lambda| < 1`), refusing
    /// eigenvalues with `||lambda| - 1| <= tol`.
    ///
    /// # Errors
    /// As [`Split::new`] ([`SplitError::NotHyperbolic`] names the eigenvalue).
    pub fn discrete(a: &OMatrix<f64, D, D>, tol: f64) -> Result<Self, SplitError> {
        Self::with_boundary(a, tol, Boundary::UnitCircle)
    }

    /// Split `a` at `boundary` (see [`Split::new`] and [`Split::discrete`]).
    ///
    /// # Errors
    /// As [`Split::new`].
    pub fn with_boundary(
        a: &OMatrix<f64, D, D>,
        tol: f64,
        boundary: Boundary,
    ) -> Result<Self, SplitError> {
        if !(tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(SplitError::InvalidTolerance { value: tol });
        }
        let (dim, _) = a.shape_generic();
        let n = a.nrows();
        check_finite(a)?;
        let fa = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
        let mut u = Mat::<f64>::zeros(n, n);
        let mut s_re = Diag::<f64>::zeros(n);
        let mut s_im = Diag::<f64>::zeros(n);
        let par = Par::Seq;
        let mut buf = MemBuffer::new(evd::evd_scratch::<f64>(
            n,
            ComputeEigenvectors::No,
            ComputeEigenvectors::Yes,
            par,
            Default::default(),
        ));
        evd::evd_real(
            fa.as_ref(),
            s_re.as_mut(),
            s_im.as_mut(),
            None,
            Some(u.as_mut()),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|_| SplitError::NoConvergence)?;

        // Blocks: (first column, size, eigenvalue with im >= 0).
        let mut blocks: Vec<(usize, usize, Eigenvalue)> = Vec::with_capacity(n);
        let mut j = 0;
        while j < n {
            let ev = Eigenvalue {
                re: s_re.column_vector()[j],
                im: s_im.column_vector()[j],
            };
            if ev.im != 0.0 && j + 1 < n {
                blocks.push((
                    j,
                    2,
                    Eigenvalue {
                        re: ev.re,
                        im: ev.im.abs(),
                    },
                ));
                j += 2;
            } else {
                blocks.push((j, 1, ev));
                j += 1;
            }
        }
        let rho = blocks
            .iter()
            .fold(0.0f64, |m, b| m.max(b.2.re.hypot(b.2.im)));
        for b in &blocks {
            let near = match boundary {
                Boundary::ImaginaryAxis => b.2.re.abs() <= tol * rho,
                Boundary::UnitCircle => (b.2.re.hypot(b.2.im) - 1.0).abs() <= tol,
            };
            if near {
                return Err(SplitError::NotHyperbolic {
                    re: b.2.re,
                    im: b.2.im,
                    tol,
                    boundary,
                });
            }
        }
        let unstable = |ev: &Eigenvalue| match boundary {
            Boundary::ImaginaryAxis => ev.re > 0.0,
            Boundary::UnitCircle => ev.re.hypot(ev.im) > 1.0,
        };
        blocks.sort_by(|x, y| {
            let sx = unstable(&x.2);
            let sy = unstable(&y.2);
            sx.cmp(&sy)
                .then(x.2.re.total_cmp(&y.2.re))
                .then(x.2.im.total_cmp(&y.2.im))
        });
        let clustered = clustered(&blocks, rho, &unstable);
        let mut t = OMatrix::<f64, D, D>::zeros_generic(dim, dim);
        let mut sizes = Vec::with_capacity(blocks.len());
        let mut eigenvalues = Vec::with_capacity(n);
        let mut col = 0;
        let mut n_stable = 0;
        for (first, size, ev) in &blocks {
            for k in 0..*size {
                let mut norm = 0.0;
                for i in 0..n {
                    norm += u[(i, first + k)] * u[(i, first + k)];
                }
                let norm = norm.sqrt();
                for i in 0..n {
                    t[(i, col)] = u[(i, first + k)] / norm;
                }
                col += 1;
            }
            if *size == 2 {
                eigenvalues.push(*ev);
                eigenvalues.push(Eigenvalue {
                    re: ev.re,
                    im: -ev.im,
                });
            } else {
                eigenvalues.push(*ev);
            }
            if !unstable(ev) {
                n_stable += size;
            }
            sizes.push(*size);
        }
        // The eigenvector basis unless the eigenvalues cluster or it is ill conditioned (a
        // cluster that the gap test misses: several zeros at the origin, where the spectral
        // radius is the cluster's own spread).
        // The Frobenius bound ||T||_F ||T^-1||_F >= cond_2(T) (the columns have unit norm, so
        // ||T||_F = sqrt(n)) decides without a singular value decomposition when it is below
        // MODAL_CONDITION; only a basis near the limit pays for the exact 2-norm one.
        if !clustered {
            if let Some(t_inv) = t.clone().try_inverse() {
                let bound = t.norm() * t_inv.norm();
                if bound <= MODAL_CONDITION {
                    return Ok(Self::with_inverse(
                        a,
                        t,
                        t_inv,
                        bound,
                        eigenvalues,
                        n_stable,
                        sizes,
                    ));
                }
            }
        }
        let condition = condition_number(&t);
        // (A NaN condition counts as ill conditioned.)
        if clustered || condition.is_nan() || condition > MODAL_CONDITION {
            let (t, sizes) = invariant_bases(a, n_stable, boundary)?;
            let condition = condition_number(&t);
            return Self::from_basis(a, t, condition, eigenvalues, n_stable, sizes);
        }
        Self::from_basis(a, t, condition, eigenvalues, n_stable, sizes)
    }

    /// The split with the basis `t` and its inverse.
    fn with_inverse(
        a: &OMatrix<f64, D, D>,
        t: OMatrix<f64, D, D>,
        t_inv: OMatrix<f64, D, D>,
        condition: f64,
        eigenvalues: Vec<Eigenvalue>,
        n_stable: usize,
        blocks: Vec<usize>,
    ) -> Self {
        let modal = &t_inv * a * &t;
        Self {
            eigenvalues,
            t,
            t_inv,
            modal,
            n_stable,
            condition,
            blocks,
        }
    }

    /// The split with the basis `t` (stable columns first) of the given block structure.
    fn from_basis(
        a: &OMatrix<f64, D, D>,
        t: OMatrix<f64, D, D>,
        condition: f64,
        eigenvalues: Vec<Eigenvalue>,
        n_stable: usize,
        blocks: Vec<usize>,
    ) -> Result<Self, SplitError> {
        let t_inv = match t.clone().try_inverse() {
            Some(inv) if condition.is_finite() && condition < 1e14 => inv,
            _ => return Err(SplitError::Defective { condition }),
        };
        Ok(Self::with_inverse(
            a,
            t,
            t_inv,
            condition,
            eigenvalues,
            n_stable,
            blocks,
        ))
    }

    /// The block sizes of the stable side (a prefix of [`blocks`](Self::blocks)).
    pub fn stable_blocks(&self) -> &[usize] {
        &self.blocks[..self.stable_block_count()]
    }

    /// The block sizes of the unstable side (the rest of [`blocks`](Self::blocks)).
    pub fn unstable_blocks(&self) -> &[usize] {
        &self.blocks[self.stable_block_count()..]
    }

    /// How many blocks the stable side has.
    fn stable_block_count(&self) -> usize {
        let mut dim = 0;
        self.blocks
            .iter()
            .take_while(|b| {
                let inside = dim < self.n_stable;
                dim += **b;
                inside
            })
            .count()
    }

    /// The dimension `N`.
    pub fn dim(&self) -> usize {
        self.t.nrows()
    }

    /// Dimension of the unstable subspace (`z2`).
    pub fn n_unstable(&self) -> usize {
        self.dim() - self.n_stable
    }

    /// `T^{-1} A T`, block diagonal (stable block, unstable block) up to round-off.
    pub fn transformed(&self, a: &OMatrix<f64, D, D>) -> OMatrix<f64, D, D> {
        &self.t_inv * a * &self.t
    }

    /// The largest entry of the off-diagonal blocks of `T^{-1} A T`, relative to `|A|_max`:
    /// how well `T` block-diagonalises `a`.
    pub fn off_diagonal_residual(&self, a: &OMatrix<f64, D, D>) -> f64 {
        let b = self.transformed(a);
        let ns = self.n_stable;
        let n = self.dim();
        let mut m = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                if (i < ns) != (j < ns) {
                    m = m.max(b[(i, j)].abs());
                }
            }
        }
        m / a.amax().max(f64::MIN_POSITIVE)
    }

    /// Rows of `T^{-1}` that give the unstable coordinates `z2 = L_u w` (a `n_u x N` matrix).
    pub fn unstable_rows(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n_unstable(), self.dim(), |i, j| {
            self.t_inv[(self.n_stable + i, j)]
        })
    }

    /// Rows of `T^{-1}` that give the stable coordinates `z1 = L_s w` (a `n_s x N` matrix).
    pub fn stable_rows(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n_stable, self.dim(), |i, j| self.t_inv[(i, j)])
    }

    /// Columns of `T` spanning the stable subspace (`N x n_s`).
    pub fn stable_columns(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.dim(), self.n_stable, |i, j| self.t[(i, j)])
    }

    /// Columns of `T` spanning the unstable subspace (`N x n_u`).
    pub fn unstable_columns(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.dim(), self.n_unstable(), |i, j| {
            self.t[(i, self.n_stable + j)]
        })
    }

    /// The stable block `A_s` of [`modal`](Self::modal) (`n_s x n_s`): `z1' = A_s z1` on the
    /// linearisation.
    pub fn stable_block(&self) -> DMatrix<f64> {
        let ns = self.n_stable;
        DMatrix::from_fn(ns, ns, |i, j| self.modal[(i, j)])
    }

    /// The unstable block `A_u` of [`modal`](Self::modal) (`n_u x n_u`).
    pub fn unstable_block(&self) -> DMatrix<f64> {
        let (ns, nu) = (self.n_stable, self.n_unstable());
        DMatrix::from_fn(nu, nu, |i, j| self.modal[(ns + i, ns + j)])
    }

    /// The slowest decay rate of the stable part, `min |Re λ|` over the stable eigenvalues
    /// (`None` without any).
    pub fn slowest_stable_rate(&self) -> Option<f64> {
        self.eigenvalues
            .iter()
            .filter(|e| e.re < 0.0)
            .map(|e| -e.re)
            .reduce(f64::min)
    }

    /// The slowest growth rate of the unstable part, `min Re λ` over the unstable eigenvalues
    /// (`None` without any).
    pub fn slowest_unstable_rate(&self) -> Option<f64> {
        self.eigenvalues
            .iter()
            .filter(|e| e.re > 0.0)
            .map(|e| e.re)
            .reduce(f64::min)
    }
}
/// Whether two eigenvalues of one side (`blocks`: first column, size, eigenvalue with `im >= 0`;
/// a complex pair's conjugate included) are closer than [`CLUSTER_GAP`] `rho`.
fn clustered(
    blocks: &[(usize, usize, Eigenvalue)],
    rho: f64,
    unstable: &impl Fn(&Eigenvalue) -> bool,
) -> bool {
    let values = |b: &(usize, usize, Eigenvalue)| {
        let e = b.2;
        let conj = Eigenvalue {
            re: e.re,
            im: -e.im,
        };
        if b.1 == 2 {
            vec![e, conj]
        } else {
            vec![e]
        }
    };
    let gap = CLUSTER_GAP * rho;
    for (i, x) in blocks.iter().enumerate() {
        // Within a pair: a double real eigenvalue may come out as a pair a +- j b, b tiny.
        if x.1 == 2 && 2.0 * x.2.im < gap {
            return true;
        }
        for y in &blocks[i + 1..] {
            if unstable(&x.2) != unstable(&y.2) {
                continue;
            }
            for p in values(x) {
                for q in values(y) {
                    if (p.re - q.re).hypot(p.im - q.im) < gap {
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// The basis `T` (stable columns first) and the block sizes of [`invariant_bases`].
type Bases<D> = (OMatrix<f64, D, D>, Vec<usize>);

/// Orthonormal bases of the stable and the unstable invariant subspaces of `a` (`n_stable`
/// the former's dimension), side by side, from the matrix sign function; the block sizes
/// `[n_stable, n - n_stable]` (empty sides left out).
///
/// The sign function `S` of `a` (of its Cayley transform `(a - I)^{-1} (a + I)` in discrete
/// time, which maps the unit disc onto the left half-plane with the same invariant subspaces)
/// comes from Newton's iteration `X <- (mu X + (mu X)^{-1}) / 2` with determinant scaling
/// `mu = |det X|^{-1/n}`; `(I - S) / 2` projects onto the stable subspace along the unstable
/// one, and its leading left singular vectors are an orthonormal basis of it.
///
/// # Errors
/// [`SplitError::InvariantSubspaces`] when the iteration does not settle in 100 steps, meets a
/// singular iterate, or its projectors do not have the ranks of the two sides.
fn invariant_bases<D: Dim>(
    a: &OMatrix<f64, D, D>,
    n_stable: usize,
    boundary: Boundary,
) -> Result<Bases<D>, SplitError>
where
    DefaultAllocator: Allocator<D, D>,
{
    let (dim, _) = a.shape_generic();
    let n = a.nrows();
    let m: DMatrix<f64> = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
    let basis = orthonormal_invariant_bases(&m, n_stable, boundary)?;
    let t = OMatrix::<f64, D, D>::from_fn_generic(dim, dim, |i, j| basis[(i, j)]);
    let sizes = [n_stable, n - n_stable]
        .into_iter()
        .filter(|&k| k > 0)
        .collect();
    Ok((t, sizes))
}

/// [`invariant_bases`] on a run-time dimension (kept apart from the generic function, whose
/// `Allocator<D, D>` bound would capture the dimensions of these matrices).
fn orthonormal_invariant_bases(
    m: &DMatrix<f64>,
    n_stable: usize,
    boundary: Boundary,
) -> Result<DMatrix<f64>, SplitError> {
    let n = m.nrows();
    let eye: DMatrix<f64> = DMatrix::identity(n, n);
    let mut x: DMatrix<f64> = match boundary {
        Boundary::ImaginaryAxis => m.clone(),
        Boundary::UnitCircle => {
            let shifted: DMatrix<f64> = m - &eye;
            let plus: DMatrix<f64> = m + &eye;
            shifted
                .lu()
                .solve(&plus)
                .ok_or(SplitError::InvariantSubspaces {
                    reason: "A - I is singular (an eigenvalue at z = 1)".into(),
                })?
        }
    };
    let mut settled = false;
    let mut last = f64::NAN;
    for step in 0..100 {
        let lu = x.clone().lu();
        // Determinant scaling while far from convergence, from the LU's diagonal (no
        // overflow: the mean of the logarithms).
        let u = lu.u();
        let log_det = (0..n).map(|i| u[(i, i)].abs().ln()).sum::<f64>() / n as f64;
        let inv: DMatrix<f64> = lu.try_inverse().ok_or(SplitError::InvariantSubspaces {
            reason: format!("the sign iteration met a singular iterate at step {step}"),
        })?;
        let change_before: f64 = (&x - &inv).norm() / x.norm();
        let mu = if change_before > 1e-2 && log_det.is_finite() {
            (-log_det).exp()
        } else {
            1.0
        };
        let next: DMatrix<f64> = (&x * mu + &inv / mu) * 0.5;
        let change: f64 = (&next - &x).norm() / next.norm();
        x = next;
        last = change;
        if !change.is_finite() {
            return Err(SplitError::InvariantSubspaces {
                reason: format!("the sign iteration's change is {change} at step {step}"),
            });
        }
        if change < 1e-13 {
            settled = true;
            break;
        }
    }
    if !settled {
        return Err(SplitError::InvariantSubspaces {
            reason: format!(
                "the sign iteration did not settle in 100 steps (last change {last:e})"
            ),
        });
    }
    // faer's SVD (nalgebra's stopped early on such a projector: its leading singular vectors
    // were off by 7e-4 of the subspace).
    let basis = |p: DMatrix<f64>, rank: usize| -> Result<DMatrix<f64>, SplitError> {
        if rank == 0 {
            return Ok(DMatrix::zeros(n, 0));
        }
        let fp = Mat::<f64>::from_fn(n, n, |i, j| p[(i, j)]);
        let svd = fp.svd().map_err(|_| SplitError::InvariantSubspaces {
            reason: "the SVD of a projector did not converge".into(),
        })?;
        let sv = svd.S().column_vector();
        let u = svd.U();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| sv[j].total_cmp(&sv[i]));
        // A projector's nonzero singular values are >= 1; the rest are round-off.
        let kept = sv[order[rank - 1]];
        let next = order.get(rank).map_or(0.0, |&k| sv[k]);
        if !(kept > 0.5 && next < 1e-6 * kept) {
            return Err(SplitError::InvariantSubspaces {
                reason: format!("a projector of rank {rank} has singular values {kept:e} (the last kept) and {next:e} (the first dropped)"),
            });
        }
        Ok(DMatrix::from_fn(n, rank, |i, j| u[(i, order[j])]))
    };
    let ps = (&eye - &x) * 0.5;
    let pu = (&eye + &x) * 0.5;
    let us = basis(ps, n_stable)?;
    let uu = basis(pu, n - n_stable)?;
    Ok(DMatrix::from_fn(n, n, |i, j| {
        if j < n_stable {
            us[(i, j)]
        } else {
            uu[(i, j - n_stable)]
        }
    }))
}

/// [`SplitError::NonFinite`] naming the first non-finite entry of `a` (column by column).
fn check_finite<D: Dim>(a: &OMatrix<f64, D, D>) -> Result<(), SplitError>
where
    DefaultAllocator: Allocator<D, D>,
{
    match a.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(SplitError::NonFinite {
            row: k % a.nrows(),
            col: k / a.nrows(),
            value: a[k],
        }),
    }
}

/// The eigenvalues of a square matrix (no eigenvectors), in faer's order.
///
/// # Errors
/// [`SplitError::NonFinite`] for a non-finite entry, [`SplitError::NoConvergence`].
pub fn eigenvalues<D: Dim>(a: &OMatrix<f64, D, D>) -> Result<Vec<Eigenvalue>, SplitError>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = a.nrows();
    check_finite(a)?;
    let fa = Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)]);
    let ev = fa.eigenvalues().map_err(|_| SplitError::NoConvergence)?;
    Ok(ev
        .iter()
        .map(|c| Eigenvalue { re: c.re, im: c.im })
        .collect())
}

/// The eigenvalues of a square matrix, with the ones a permutation isolates taken exactly
/// first (the permutation step of LAPACK's `gebal`): a state whose column (or row) has no
/// off-diagonal entry among the states left is an eigenvector (or left eigenvector) of the
/// diagonal entry, which is then an eigenvalue to the bit. A rigid body (a double pole at
/// `s = 0`: a Jordan block, which any eigenvalue iteration splits by about `sqrt(eps |A|)`) in
/// a companion or modal form is found at 0 exactly; the rest are the eigenvalues of what is
/// left, in faer's order after the isolated ones.
///
/// # Errors
/// As [`eigenvalues`].
pub fn eigenvalues_isolating(a: &DMatrix<f64>) -> Result<Vec<Eigenvalue>, SplitError> {
    check_finite(a)?;
    let mut active: Vec<usize> = (0..a.nrows()).collect();
    let mut out = Vec::with_capacity(a.nrows());
    loop {
        let isolated = active.iter().position(|&j| {
            let column = active.iter().all(|&i| i == j || a[(i, j)] == 0.0);
            column || active.iter().all(|&i| i == j || a[(j, i)] == 0.0)
        });
        let Some(k) = isolated else { break };
        let j = active.remove(k);
        out.push(Eigenvalue {
            re: a[(j, j)],
            im: 0.0,
        });
    }
    if !active.is_empty() {
        let rest = a.select_rows(&active).select_columns(&active);
        out.extend(eigenvalues(&rest)?);
    }
    Ok(out)
}

/// 2-norm condition number `sigma_max / sigma_min` (infinite for a singular matrix).
pub fn condition_number<D: Dim>(m: &OMatrix<f64, D, D>) -> f64
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = m.nrows();
    let fm = Mat::<f64>::from_fn(n, n, |i, j| m[(i, j)]);
    let Ok(sv) = fm.singular_values() else {
        return f64::INFINITY;
    };
    let max = sv.iter().cloned().fold(0.0f64, f64::max);
    let min = sv.iter().cloned().fold(f64::INFINITY, f64::min);
    if min == 0.0 {
        f64::INFINITY
    } else {
        max / min
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SMatrix;

    #[test]
    fn splits_a_known_matrix() {
        // Block diagonal with eigenvalues -1 +- 2j, 3, -4, rotated by a known similarity.
        let d = SMatrix::<f64, 4, 4>::from_row_slice(&[
            -1.0, 2.0, 0.0, 0.0, //
            -2.0, -1.0, 0.0, 0.0, //
            0.0, 0.0, 3.0, 0.0, //
            0.0, 0.0, 0.0, -4.0,
        ]);
        let s = SMatrix::<f64, 4, 4>::from_row_slice(&[
            1.0, 0.5, 0.0, 0.2, //
            0.0, 1.0, 0.3, 0.0, //
            0.1, 0.0, 1.0, 0.4, //
            0.0, 0.2, 0.0, 1.0,
        ]);
        let a = s * d * s.try_inverse().unwrap();
        let sp = Split::new(&a, DEFAULT_HYPERBOLICITY_TOL).unwrap();
        assert_eq!(sp.n_stable, 3);
        assert_eq!(sp.n_unstable(), 1);
        let ev = &sp.eigenvalues;
        assert!((ev[0].re + 4.0).abs() < 1e-12 && ev[0].im == 0.0);
        assert!((ev[1].re + 1.0).abs() < 1e-12 && (ev[1].im - 2.0).abs() < 1e-12);
        assert!((ev[2].im + 2.0).abs() < 1e-12);
        assert!((ev[3].re - 3.0).abs() < 1e-12);
        assert!(sp.off_diagonal_residual(&a) < 1e-12);
        assert!((sp.t * sp.t_inv - SMatrix::<f64, 4, 4>::identity()).amax() < 1e-12);
        assert!(sp.condition >= 1.0 && sp.condition.is_finite());
        // The modal form: a rotation block for -1 +- 2j, then -4 before it, 3 last.
        assert!((sp.modal - sp.transformed(&a)).amax() < 1e-12);
        // The complex pair's 2x2 block has trace -2 and determinant 5 (eigenvalues -1 +- 2j).
        let blk = sp.modal.fixed_view::<2, 2>(1, 1);
        assert!((blk.trace() + 2.0).abs() < 1e-12 && (blk.determinant() - 5.0).abs() < 1e-11);
        assert!(sp.modal[(1, 0)].abs() < 1e-12 && sp.modal[(3, 1)].abs() < 1e-12);
        assert_eq!(sp.slowest_stable_rate(), Some(sp.eigenvalues[1].re.abs()));
        assert!((sp.slowest_unstable_rate().unwrap() - 3.0).abs() < 1e-12);
        // The same on a run-time dimension.
        let ad = nalgebra::DMatrix::from_fn(4, 4, |i, j| a[(i, j)]);
        let sd = Split::new(&ad, DEFAULT_HYPERBOLICITY_TOL).unwrap();
        assert_eq!(sd.n_stable, 3);
        assert_eq!(sd.eigenvalues, sp.eigenvalues);
    }

    /// A double unstable eigenvalue (a Jordan block) beside a double stable one, in rotated
    /// coordinates: no eigenvector basis exists, the orthonormal invariant bases do. Checked
    /// against the subspaces known by construction.
    #[test]
    fn splits_a_defective_matrix_with_orthonormal_bases() {
        let j = nalgebra::DMatrix::from_row_slice(
            4,
            4,
            &[
                2.0, 1.0, 0.0, 0.0, //
                0.0, 2.0, 0.0, 0.0, //
                0.0, 0.0, -0.5, 1.0, //
                0.0, 0.0, 0.0, -0.5,
            ],
        );
        let v = nalgebra::DMatrix::from_row_slice(
            4,
            4,
            &[
                1.0, 0.3, -0.2, 0.1, //
                0.2, 1.0, 0.4, 0.0, //
                -0.1, 0.5, 1.0, 0.3, //
                0.3, 0.0, 0.2, 1.0,
            ],
        );
        let a = &v * &j * v.clone().try_inverse().unwrap();
        for (m, boundary) in [
            (a.clone(), Boundary::ImaginaryAxis),
            // exp(a) has the same invariant subspaces: e^2 (unstable), e^-0.5 (stable).
            (a.clone().exp(), Boundary::UnitCircle),
        ] {
            let sp = Split::with_boundary(&m, DEFAULT_HYPERBOLICITY_TOL, boundary).unwrap();
            assert_eq!(sp.n_stable, 2);
            assert_eq!(sp.blocks, vec![2, 2]);
            assert_eq!(sp.stable_blocks(), &[2]);
            assert_eq!(sp.unstable_blocks(), &[2]);
            // Orthonormal columns on each side.
            let s = sp.stable_columns();
            let u = sp.unstable_columns();
            assert!((s.transpose() * &s - nalgebra::DMatrix::identity(2, 2)).amax() < 1e-12);
            assert!((u.transpose() * &u - nalgebra::DMatrix::identity(2, 2)).amax() < 1e-12);
            // They span the known subspaces: the columns 2, 3 (stable) and 0, 1 (unstable) of v.
            let resid = |basis: &nalgebra::DMatrix<f64>, cols: [usize; 2]| {
                let x = nalgebra::DMatrix::from_fn(4, 2, |i, k| v[(i, cols[k])]);
                let p = basis * basis.transpose();
                (&x - &p * &x).amax() / x.amax()
            };
            assert!(resid(&s, [2, 3]) < 1e-12, "stable {}", resid(&s, [2, 3]));
            assert!(resid(&u, [0, 1]) < 1e-12, "unstable {}", resid(&u, [0, 1]));
            assert!(sp.off_diagonal_residual(&m) < 1e-12);
            // The blocks keep the eigenvalues: traces and determinants by hand.
            let (ls, lu) = (sp.stable_block(), sp.unstable_block());
            let (es, eu) = match boundary {
                Boundary::ImaginaryAxis => (-0.5f64, 2.0f64),
                Boundary::UnitCircle => ((-0.5f64).exp(), 2.0f64.exp()),
            };
            assert!((ls.trace() - 2.0 * es).abs() < 1e-10 * es.abs().max(1.0));
            assert!((lu.trace() - 2.0 * eu).abs() < 1e-10 * eu);
            assert!((lu.determinant() - eu * eu).abs() < 1e-9 * eu * eu);
        }
        // The zero dynamics of (s - 1)^2 (s + 3)^2 / ((s + 1)(s + 2)(s + 4)(s + 5)(s + 6)(s + 7))
        // in the linear normal form's coordinates: a double zero on each side. (nalgebra's SVD
        // of the unstable projector stopped early here: a coupling of 7e-3 between the sides.)
        let a = nalgebra::DMatrix::from_row_slice(
            4,
            4,
            &[
                -3.9562706880665655,
                -1.8938404359325376,
                0.09330648071984612,
                -0.003034370890913695,
                -1.1462568655195735,
                -0.0935218430537672,
                1.6947458346413256,
                -0.055113936228862015,
                -3.407475170006101,
                0.038818373981094195,
                -0.5924520336996884,
                -0.10223272465276921,
                -0.666157273572608,
                0.9272357587259267,
                0.7995865523083938,
                0.6422445648200206,
            ],
        );
        let sp = Split::new(&a, DEFAULT_HYPERBOLICITY_TOL).unwrap();
        assert_eq!(sp.blocks, vec![2, 2]);
        assert!(
            sp.off_diagonal_residual(&a) < 1e-13,
            "{}",
            sp.off_diagonal_residual(&a)
        );
        let (ls, lu) = (sp.stable_block(), sp.unstable_block());
        assert!((ls.trace() + 6.0).abs() < 1e-12 && (ls.determinant() - 9.0).abs() < 1e-11);
        assert!((lu.trace() - 2.0).abs() < 1e-12 && (lu.determinant() - 1.0).abs() < 1e-11);
        // Distinct, well-separated eigenvalues keep the real modal form.
        let d = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            2.0, 1.0, -0.5, -3.0,
        ]));
        let sp = Split::new(&(&v * d * v.clone().try_inverse().unwrap()), 1e-8).unwrap();
        assert_eq!(sp.blocks, vec![1, 1, 1, 1]);
    }

    #[test]
    fn isolated_eigenvalues_are_exact() {
        // The companion form of s^2 (s + 1)(s + 2): a double pole at 0 (a Jordan block, which
        // an eigenvalue iteration splits by about sqrt(eps)) found at 0 to the bit.
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, //
                0.0, 0.0, 1.0, 0.0, //
                0.0, 0.0, 0.0, 1.0, //
                0.0, 0.0, -2.0, -3.0,
            ],
        );
        let mut ev = eigenvalues_isolating(&a).unwrap();
        ev.sort_by(|x, y| x.re.total_cmp(&y.re));
        assert_eq!(ev[2], Eigenvalue { re: 0.0, im: 0.0 });
        assert_eq!(ev[3], Eigenvalue { re: 0.0, im: 0.0 });
        assert!((ev[0].re + 2.0).abs() < 1e-14 && (ev[1].re + 1.0).abs() < 1e-14);
        // Nothing to isolate: faer's eigenvalues, unchanged.
        let b = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.5, -1.0, 0.3, 2.0, 0.7, -0.2, 0.1]);
        assert_eq!(eigenvalues_isolating(&b).unwrap(), eigenvalues(&b).unwrap());
    }

    #[test]
    fn refuses_a_centre() {
        let a = SMatrix::<f64, 2, 2>::from_row_slice(&[0.0, 1.0, -1.0, 0.0]);
        match Split::new(&a, 1e-8) {
            Err(SplitError::NotHyperbolic { re, im, .. }) => {
                assert!(re.abs() < 1e-12 && (im - 1.0).abs() < 1e-12)
            }
            other => panic!("expected NotHyperbolic, got {other:?}"),
        }
    }

    #[test]
    fn refuses_bad_input() {
        let mut a = SMatrix::<f64, 2, 2>::identity();
        assert!(matches!(
            Split::new(&a, f64::NAN),
            Err(SplitError::InvalidTolerance { .. })
        ));
        a[(1, 0)] = f64::NAN;
        assert!(matches!(
            Split::new(&a, 1e-8),
            Err(SplitError::NonFinite { row: 1, col: 0, .. })
        ));
    }
}
