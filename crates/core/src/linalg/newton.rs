//! Damped Newton's method for a small square system `r(z) = 0`, with the exact Jacobian by
//! forward-mode automatic differentiation (dual numbers): one evaluation of `r` per column.
//!
//! Each iteration solves `J dz = r` ([`solve_in_place`]) and halves the step `z - lambda dz`
//! until the residual's largest component decreases (or `lambda` falls below
//! [`Newton::min_damping`]); it stops once that residual is below `tol (1 + |z|_inf)`.

use nalgebra::{DMatrix, DVector};
use num_dual::Dual64;

use super::solve_in_place;

/// The settings of [`Newton::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newton {
    /// The most Newton steps taken.
    pub max_iterations: usize,
    /// Converged when `|r(z)|_inf <= tol (1 + |z|_inf)`.
    pub tol: f64,
    /// The smallest damping factor of a step: below it the step is taken as it is.
    pub min_damping: f64,
}

impl Default for Newton {
    /// 50 iterations, `tol = 1e-13`, damping down to `1e-4`.
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tol: 1e-13,
            min_damping: 1e-4,
        }
    }
}

/// Why [`Newton::solve`] found no root.
#[derive(Debug, Clone, PartialEq)]
pub enum NewtonError<E> {
    /// The residual function failed.
    Residual(E),
    /// No root within [`Newton::max_iterations`] (or a singular Jacobian, or a non-finite
    /// residual): the last residual's largest component.
    NoRoot {
        /// `|r(z)|_inf` at the last iterate (`inf` if not finite).
        residual: f64,
        /// The iteration cap, [`Newton::max_iterations`].
        iterations: usize,
    },
}

/// The largest `|v_i|` of the real parts, `inf` if one is not finite (a non-finite residual
/// is a failure, not a zero).
fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |m, x| {
        if x.is_finite() {
            m.max(x.abs())
        } else {
            f64::INFINITY
        }
    })
}

/// `z` as dual numbers with zero derivative parts.
fn constant(z: &[f64]) -> Vec<Dual64> {
    z.iter().map(|&v| Dual64::from(v)).collect()
}

impl Newton {
    /// A root of `residual` (`n` equations in `n` unknowns, evaluated on dual numbers) from
    /// the starting point `z`.
    ///
    /// # Errors
    /// [`NewtonError::Residual`] with the residual's own error;
    /// [`NewtonError::NoRoot`] when the iteration does not converge.
    pub fn solve<E, F>(&self, mut residual: F, mut z: Vec<f64>) -> Result<Vec<f64>, NewtonError<E>>
    where
        F: FnMut(&[Dual64]) -> Result<Vec<Dual64>, E>,
    {
        let n = z.len();
        let mut eval = |z: &[Dual64]| residual(z).map_err(NewtonError::Residual);
        let mut last = f64::INFINITY;
        for iteration in 0..=self.max_iterations {
            let r0: Vec<f64> = eval(&constant(&z))?.iter().map(|v| v.re).collect();
            let norm = max_abs(r0.iter().copied());
            let scale = 1.0 + z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            last = norm;
            if norm <= self.tol * scale {
                return Ok(z);
            }
            if !norm.is_finite() || iteration == self.max_iterations {
                break;
            }
            let mut jac = DMatrix::<f64>::zeros(n, n);
            for j in 0..n {
                let zd: Vec<Dual64> = z
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| Dual64::new(v, if i == j { 1.0 } else { 0.0 }))
                    .collect();
                for (i, r) in eval(&zd)?.iter().enumerate() {
                    jac[(i, j)] = r.eps;
                }
            }
            let mut step = DVector::from_vec(r0);
            if !solve_in_place(&mut jac, &mut step) {
                break;
            }
            // Damped: halve the step until the residual decreases.
            let mut lambda = 1.0;
            loop {
                let trial: Vec<f64> = z
                    .iter()
                    .zip(step.iter())
                    .map(|(a, s)| a - lambda * s)
                    .collect();
                let nt = max_abs(eval(&constant(&trial))?.iter().map(|v| v.re));
                if nt < norm || lambda < self.min_damping {
                    z = trial;
                    break;
                }
                lambda *= 0.5;
            }
        }
        Err(NewtonError::NoRoot {
            residual: last,
            iterations: self.max_iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::DualNum;

    /// `x^2 + y^2 = 4`, `x = y`: the root `(sqrt 2, sqrt 2)` from `(1, 0.5)`.
    fn circle_and_line(z: &[Dual64]) -> Result<Vec<Dual64>, ()> {
        Ok(vec![z[0] * z[0] + z[1] * z[1] - 4.0, z[0] - z[1]])
    }

    #[test]
    fn finds_an_analytic_root() {
        let z = Newton::default()
            .solve(circle_and_line, vec![1.0, 0.5])
            .expect("root");
        let root = 2f64.sqrt();
        assert!((z[0] - root).abs() < 1e-14, "{z:?}");
        assert!((z[1] - root).abs() < 1e-14, "{z:?}");
    }

    #[test]
    fn damping_reaches_the_root_of_a_flat_function() {
        // atan(z) = 0: the undamped Newton step from z = 2 overshoots and diverges.
        let z = Newton::default()
            .solve(|z: &[Dual64]| Ok::<_, ()>(vec![z[0].atan()]), vec![2.0])
            .expect("root");
        assert!(z[0].abs() < 1e-13, "{z:?}");
    }

    #[test]
    fn reports_no_root_and_residual_errors() {
        // z^2 + 1 = 0 has no real root.
        let none = Newton::default().solve(
            |z: &[Dual64]| Ok::<_, ()>(vec![z[0] * z[0] + 1.0]),
            vec![0.5],
        );
        assert!(
            matches!(none, Err(NewtonError::NoRoot { iterations: 50, .. })),
            "{none:?}"
        );
        let failed =
            Newton::default().solve(|_: &[Dual64]| Err::<Vec<Dual64>, _>("model"), vec![0.0]);
        assert_eq!(failed, Err(NewtonError::Residual("model")));
    }
}
