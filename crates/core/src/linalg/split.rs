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
use nalgebra::{DMatrix, SMatrix};
use serde::{Deserialize, Serialize};

/// One eigenvalue `re + j im`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Eigenvalue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// Errors of the splitting layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplitError {
    /// An eigenvalue on (or too near) the imaginary axis: the equilibrium is not hyperbolic and
    /// the stable inverse does not exist.
    #[error(
        "not hyperbolic: eigenvalue {re:.6e} + {im:.6e}j has |Re| below {tol:e} x spectral radius"
    )]
    NotHyperbolic {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// The relative tolerance.
        tol: f64,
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

/// The stable/unstable split of an `N x N` matrix `A`.
#[derive(Debug, Clone, PartialEq)]
pub struct Split<const N: usize> {
    /// The eigenvalues, stable ones first, each group sorted by real part then imaginary part,
    /// in the order of the columns of `t` (a complex pair: `+im` then `-im`).
    pub eigenvalues: Vec<Eigenvalue>,
    /// `T`: columns are a real basis of the stable subspace, then of the unstable subspace.
    pub t: SMatrix<f64, N, N>,
    /// `T^{-1}`.
    pub t_inv: SMatrix<f64, N, N>,
    /// Dimension of the stable subspace (`z1`).
    pub n_stable: usize,
    /// 2-norm condition number of `T`.
    pub condition: f64,
}

/// Default relative hyperbolicity tolerance: `|Re lambda| < 1e-8 rho(A)` is an error.
pub const DEFAULT_HYPERBOLICITY_TOL: f64 = 1e-8;

impl<const N: usize> Split<N> {
    /// Split `a`, refusing eigenvalues with `|Re| < tol * rho(a)` (`rho` the spectral radius).
    ///
    /// # Errors
    /// [`SplitError::NotHyperbolic`] naming the eigenvalue; [`SplitError::NonFinite`],
    /// [`SplitError::NoConvergence`], [`SplitError::Defective`], [`SplitError::InvalidTolerance`].
    pub fn new(a: &SMatrix<f64, N, N>, tol: f64) -> Result<Self, SplitError> {
        if !(tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(SplitError::InvalidTolerance { value: tol });
        }
        for j in 0..N {
            for i in 0..N {
                let v = a[(i, j)];
                if !v.is_finite() {
                    return Err(SplitError::NonFinite {
                        row: i,
                        col: j,
                        value: v,
                    });
                }
            }
        }
        let fa = Mat::<f64>::from_fn(N, N, |i, j| a[(i, j)]);
        let mut u = Mat::<f64>::zeros(N, N);
        let mut s_re = Diag::<f64>::zeros(N);
        let mut s_im = Diag::<f64>::zeros(N);
        let par = Par::Seq;
        let mut buf = MemBuffer::new(evd::evd_scratch::<f64>(
            N,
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
        let mut blocks: Vec<(usize, usize, Eigenvalue)> = Vec::with_capacity(N);
        let mut j = 0;
        while j < N {
            let ev = Eigenvalue {
                re: s_re.column_vector()[j],
                im: s_im.column_vector()[j],
            };
            if ev.im != 0.0 && j + 1 < N {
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
            if b.2.re.abs() <= tol * rho {
                return Err(SplitError::NotHyperbolic {
                    re: b.2.re,
                    im: b.2.im,
                    tol,
                });
            }
        }
        blocks.sort_by(|x, y| {
            let sx = x.2.re > 0.0;
            let sy = y.2.re > 0.0;
            sx.cmp(&sy)
                .then(x.2.re.total_cmp(&y.2.re))
                .then(x.2.im.total_cmp(&y.2.im))
        });
        let mut t = SMatrix::<f64, N, N>::zeros();
        let mut eigenvalues = Vec::with_capacity(N);
        let mut col = 0;
        let mut n_stable = 0;
        for (first, size, ev) in &blocks {
            for k in 0..*size {
                let mut norm = 0.0;
                for i in 0..N {
                    norm += u[(i, first + k)] * u[(i, first + k)];
                }
                let norm = norm.sqrt();
                for i in 0..N {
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
            if ev.re < 0.0 {
                n_stable += size;
            }
        }
        let condition = condition_number(&t);
        let t_inv = match t.try_inverse() {
            Some(inv) if condition.is_finite() && condition < 1e14 => inv,
            _ => return Err(SplitError::Defective { condition }),
        };
        Ok(Self {
            eigenvalues,
            t,
            t_inv,
            n_stable,
            condition,
        })
    }

    /// Dimension of the unstable subspace (`z2`).
    pub fn n_unstable(&self) -> usize {
        N - self.n_stable
    }

    /// `T^{-1} A T`, block diagonal (stable block, unstable block) up to round-off.
    pub fn transformed(&self, a: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
        self.t_inv * a * self.t
    }

    /// The largest entry of the off-diagonal blocks of `T^{-1} A T`, relative to `|A|_max`:
    /// how well `T` block-diagonalises `a`.
    pub fn off_diagonal_residual(&self, a: &SMatrix<f64, N, N>) -> f64 {
        let b = self.transformed(a);
        let ns = self.n_stable;
        let mut m = 0.0f64;
        for i in 0..N {
            for j in 0..N {
                if (i < ns) != (j < ns) {
                    m = m.max(b[(i, j)].abs());
                }
            }
        }
        m / a.amax().max(f64::MIN_POSITIVE)
    }

    /// Rows of `T^{-1}` that give the unstable coordinates `z2 = L_u w` (a `n_u x N` matrix).
    pub fn unstable_rows(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n_unstable(), N, |i, j| {
            self.t_inv[(self.n_stable + i, j)]
        })
    }

    /// Rows of `T^{-1}` that give the stable coordinates `z1 = L_s w` (a `n_s x N` matrix).
    pub fn stable_rows(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n_stable, N, |i, j| self.t_inv[(i, j)])
    }
}

/// 2-norm condition number `sigma_max / sigma_min` (infinite for a singular matrix).
pub fn condition_number<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    let fm = Mat::<f64>::from_fn(N, N, |i, j| m[(i, j)]);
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
