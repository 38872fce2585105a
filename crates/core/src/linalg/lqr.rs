//! Linear-quadratic regulator design: the stabilising solution of the continuous algebraic
//! Riccati equation by the matrix sign function.
//!
//! For `x' = A x + B u` and the cost `int (x^T Q x + u^T R u) dt` (single input here, `R = r`),
//! the optimal feedback is `u = -K x` with `K = B^T X / r`, where `X` solves
//! `A^T X + X A - X B B^T X / r + Q = 0`. With the Hamiltonian
//! `H = [[A, -B B^T / r], [-Q, -A^T]]` and `W = sign(H)` (Newton's iteration
//! `Z <- (c Z + (c Z)^{-1}) / 2` with determinant scaling `c`), `X` solves
//! `[W12; W22 + I] X = -[W11 + I; W21]` (Roberts 1971; least squares). The closed loop
//! `A - B K` is Hurwitz when `(A, B)` is stabilisable and `(A, Q)` detectable.

use nalgebra::{DMatrix, DVector};

/// Errors of the LQR design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LqrError {
    /// Dimensions that do not fit.
    #[error("LQR weights do not fit: {what}")]
    Dimensions {
        /// What does not fit.
        what: String,
    },
    /// A weight that is not positive (semi)definite or not finite.
    #[error("invalid LQR weight {name} = {}: {reason}", crate::display::Short(*value))]
    Weight {
        /// Which weight.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The constraint.
        reason: &'static str,
    },
    /// The Hamiltonian has eigenvalues on the imaginary axis, or the sign iteration failed:
    /// `(A, B)` is not stabilisable or `(A, Q)` not detectable.
    #[error("no stabilising LQR solution: {reason}")]
    NoSolution {
        /// What failed.
        reason: String,
    },
}

/// The LQR gain row `K` (`u = -K x`) for `x' = A x + b u` with state weight `Q` and input
/// weight `r`.
///
/// # Errors
/// [`LqrError`].
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> Result<DVector<f64>, LqrError> {
    let n = a.nrows();
    if a.ncols() != n || b.len() != n || q.nrows() != n || q.ncols() != n {
        return Err(LqrError::Dimensions {
            what: format!(
                "A is {}x{}, b has {}, Q is {}x{}",
                a.nrows(),
                a.ncols(),
                b.len(),
                q.nrows(),
                q.ncols()
            ),
        });
    }
    if !(r.is_finite() && r > 0.0) {
        return Err(LqrError::Weight {
            name: "r",
            value: r,
            reason: "must be finite and > 0",
        });
    }
    for v in a.iter().chain(b.iter()).chain(q.iter()) {
        if !v.is_finite() {
            return Err(LqrError::Weight {
                name: "A, b or Q",
                value: *v,
                reason: "must be finite",
            });
        }
    }
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    let g = b * b.transpose() / r;
    for i in 0..n {
        for j in 0..n {
            h[(i, j)] = a[(i, j)];
            h[(i, n + j)] = -g[(i, j)];
            h[(n + i, j)] = -q[(i, j)];
            h[(n + i, n + j)] = -a[(j, i)];
        }
    }
    let x = riccati_by_sign(h, n)?;
    let x = (&x + x.transpose()) * 0.5;
    let k = &x * b / r;
    if k.iter().any(|v| !v.is_finite()) {
        return Err(LqrError::NoSolution {
            reason: "the Riccati solution is not finite".into(),
        });
    }
    // The stabilising solution makes A - b K Hurwitz and solves the equation.
    check_stabilising(a, &x, &g, q, &(a - b * k.transpose()), "b")?;
    Ok(k)
}

/// The LQR design of a plant with several inputs (issue 23): the gain matrix `K` (`m x n`,
/// `u = -K x`) for `x' = A x + B u` with `B` of `m` columns, state weight `Q` (`n x n`) and
/// input weight `R` (`m x m`, symmetric positive definite), with the stabilising Riccati
/// solution `X` of `A^T X + X A - X B R^{-1} B^T X + Q = 0`: `K = R^{-1} B^T X`.
///
/// # Errors
/// [`LqrError::Dimensions`] for sizes that do not fit, [`LqrError::Weight`] for a non-finite
/// entry or an `R` that is not symmetric positive definite, [`LqrError::NoSolution`] as
/// [`lqr`].
pub fn lqr_matrix(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LqrError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) || m == 0 {
        return Err(LqrError::Dimensions {
            what: format!(
                "A is {}x{}, B is {}x{}, Q is {}x{}, R is {}x{}",
                a.nrows(),
                a.ncols(),
                b.nrows(),
                b.ncols(),
                q.nrows(),
                q.ncols(),
                r.nrows(),
                r.ncols()
            ),
        });
    }
    for v in a.iter().chain(b.iter()).chain(q.iter()).chain(r.iter()) {
        if !v.is_finite() {
            return Err(LqrError::Weight {
                name: "A, B, Q or R",
                value: *v,
                reason: "must be finite",
            });
        }
    }
    let asym = (r - r.transpose()).amax();
    if asym > 1e-12 * r.amax().max(f64::MIN_POSITIVE) {
        return Err(LqrError::Weight {
            name: "R (largest |R - R^T|)",
            value: asym,
            reason: "R must be symmetric",
        });
    }
    let Some(chol) = r.clone().cholesky() else {
        return Err(LqrError::Weight {
            name: "R (smallest diagonal entry)",
            value: (0..m).map(|i| r[(i, i)]).fold(f64::INFINITY, f64::min),
            reason: "R must be positive definite",
        });
    };
    // R^{-1} B^T, by the Cholesky factor.
    let rib = chol.solve(&b.transpose());
    let g = b * &rib;
    let g = (&g + g.transpose()) * 0.5;
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            h[(i, j)] = a[(i, j)];
            h[(i, n + j)] = -g[(i, j)];
            h[(n + i, j)] = -q[(i, j)];
            h[(n + i, n + j)] = -a[(j, i)];
        }
    }
    let x = riccati_by_sign(h, n)?;
    let x = (&x + x.transpose()) * 0.5;
    let k = &rib * &x;
    if k.iter().any(|v| !v.is_finite()) {
        return Err(LqrError::NoSolution {
            reason: "the Riccati solution is not finite".into(),
        });
    }
    check_stabilising(a, &x, &g, q, &(a - b * &k), "B")?;
    Ok((k, x))
}

/// The solution `X` of the Riccati equation whose Hamiltonian is `h` (`2n x 2n`), by the
/// matrix sign function (see the module), not yet symmetrised.
fn riccati_by_sign(h: DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, LqrError> {
    // Newton's iteration for sign(H) with determinant scaling.
    let m = 2 * n;
    let mut z = h;
    let mut converged = false;
    for _ in 0..100 {
        let Some(zi) = z.clone().try_inverse() else {
            return Err(LqrError::NoSolution {
                reason: "the Hamiltonian is singular (an eigenvalue at zero)".into(),
            });
        };
        let det = z.clone().lu().determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / m as f64)
        } else {
            1.0
        };
        let next = (&z * c + &zi / c) * 0.5;
        let change = (&next - &z).norm() / next.norm().max(1.0);
        z = next;
        if !change.is_finite() {
            break;
        }
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(LqrError::NoSolution {
            reason: "the sign iteration of the Hamiltonian did not converge (eigenvalues on the imaginary axis?)".into(),
        });
    }
    let w11 = z.view((0, 0), (n, n)).into_owned();
    let w12 = z.view((0, n), (n, n)).into_owned();
    let w21 = z.view((n, 0), (n, n)).into_owned();
    let w22 = z.view((n, n), (n, n)).into_owned();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(&w22 + &eye));
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(&w11 + &eye)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-&w21));
    let svd = lhs.svd(true, true);
    svd.solve(&rhs, 1e-12).map_err(|e| LqrError::NoSolution {
        reason: e.to_string(),
    })
}

/// Error unless `x` solves the Riccati equation `A' X + X A - X G X + Q = 0` (to `1e-8` of its
/// terms' size) and the closed loop `closed = A - B K` is Hurwitz (the stabilising solution);
/// `input` names the input matrix in the message (`b` for one input, `B` for several).
fn check_stabilising(
    a: &DMatrix<f64>,
    x: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    closed: &DMatrix<f64>,
    input: &str,
) -> Result<(), LqrError> {
    let residual = a.transpose() * x + x * a - x * g * x + q;
    let scale = x.norm() * (a.norm() + g.norm() * x.norm()) + q.norm();
    let growth = super::split::eigenvalues(closed)
        .map_err(|e| LqrError::NoSolution {
            reason: e.to_string(),
        })?
        .iter()
        .fold(f64::NEG_INFINITY, |m, e| m.max(e.re));
    if growth.is_nan() || growth >= 0.0 || residual.norm() > 1e-8 * scale.max(1.0) {
        return Err(LqrError::NoSolution {
            reason: format!(
                "the closed loop A - {input} K is not stable (largest real part {growth:e}): (A, {input}) is not stabilisable or (A, Q) not detectable"
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_riccati_by_hand() {
        // x' = a x + u, Q = q, r: X = r (a + sqrt(a^2 + q / r)), K = X / r.
        for (a, q, r) in [(1.0, 1.0, 1.0), (-2.0, 3.0, 0.5), (4.0, 0.1, 10.0)] {
            let k = lqr(
                &DMatrix::from_element(1, 1, a),
                &DVector::from_element(1, 1.0),
                &DMatrix::from_element(1, 1, q),
                r,
            )
            .unwrap();
            let want = a + (a * a + q / r).sqrt();
            assert!(
                (k[0] - want).abs() < 1e-10 * want.abs().max(1.0),
                "{a} {q} {r}: {} vs {want}",
                k[0]
            );
        }
    }

    #[test]
    fn double_integrator_by_hand_and_riccati_residual() {
        // x'' = u, Q = I, r = 1: K = (1, sqrt(3)).
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DVector::from_vec(vec![0.0, 1.0]);
        let k = lqr(&a, &b, &DMatrix::identity(2, 2), 1.0).unwrap();
        assert!(
            (k[0] - 1.0).abs() < 1e-10 && (k[1] - 3f64.sqrt()).abs() < 1e-10,
            "{k}"
        );
    }

    #[test]
    fn unstabilisable_is_an_error() {
        // An uncontrollable unstable mode.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = DVector::from_vec(vec![0.0, 1.0]);
        assert!(lqr(&a, &b, &DMatrix::identity(2, 2), 1.0).is_err());
        assert!(matches!(
            lqr(&a, &b, &DMatrix::identity(2, 2), 0.0),
            Err(LqrError::Weight { name: "r", .. })
        ));
    }
}
