//! Eigendecomposition of a linearisation into its stable and unstable parts: the linear
//! transformation `(eta, eta') = T (z1, z2)` of (24), with `A_z1 = (T^{-1} A T)_{11}` Hurwitz and
//! `-A_z2 = -(T^{-1} A T)_{22}` Hurwitz.
//!
//! The eigenvectors come from faer's real eigendecomposition (`evd_real`), where a complex pair
//! `lambda = a +- j b` is packed as the two real columns `(Re v, Im v)`: a real basis of its
//! two-dimensional invariant subspace. Stacking the stable bases, then the unstable ones, gives
//! `T`; its inverse's rows are the left projections `z1 = L_s w`, `z2 = L_u w`.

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
    /// The eigenvalues, stable ones first, each group sorted by real part then imaginary part,
    /// in the order of the columns of `t` (a complex pair: `+im` then `-im`).
    pub eigenvalues: Vec<Eigenvalue>,
    /// `T`: columns are a real basis of the stable subspace, then of the unstable subspace.
    pub t: OMatrix<f64, D, D>,
    /// `T^{-1}`.
    pub t_inv: OMatrix<f64, D, D>,
    /// `T^{-1} A T`: block diagonal in the real modal form (a `1 x 1` block per real
    /// eigenvalue, `[[a, b], [-b, a]]` per complex pair), up to round-off.
    pub modal: OMatrix<f64, D, D>,
    /// Dimension of the stable subspace (`z1`).
    pub n_stable: usize,
    /// 2-norm condition number of `T`.
    pub condition: f64,
}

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
        let mut t = OMatrix::<f64, D, D>::zeros_generic(dim, dim);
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
        }
        let condition = condition_number(&t);
        let t_inv = match t.clone().try_inverse() {
            Some(inv) if condition.is_finite() && condition < 1e14 => inv,
            _ => return Err(SplitError::Defective { condition }),
        };
        let modal = &t_inv * a * &t;
        Ok(Self {
            eigenvalues,
            t,
            t_inv,
            modal,
            n_stable,
            condition,
        })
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
