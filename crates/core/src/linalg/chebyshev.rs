//! Chebyshev-Lobatto points on `[-1, 1]`: the differentiation matrix, barycentric
//! interpolation and the highest Chebyshev coefficients (the discretisation of the spectral
//! method, [`Method::Spectral`](crate::inversion::Method::Spectral)).
//!
//! The formulas are the classical ones (Trefethen, *Spectral Methods in MATLAB*, ch. 6;
//! Berrut & Trefethen, *Barycentric Lagrange interpolation*, 2004), with the points in
//! ascending order.

/// The `n + 1` Chebyshev-Lobatto points `x_j = -cos(j pi / n)`, `j = 0..=n`, ascending, computed
/// as `sin(pi (2 j - n) / (2 n))` so that they are exactly symmetric.
///
/// `n = 0` gives the single point `0`.
pub fn lobatto_points(n: usize) -> Vec<f64> {
    if n == 0 {
        return vec![0.0];
    }
    let nf = n as f64;
    (0..=n)
        .map(|j| (std::f64::consts::PI * (2.0 * j as f64 - nf) / (2.0 * nf)).sin())
        .collect()
}

/// The barycentric weights of the Lobatto points of [`lobatto_points`]: `(-1)^j`, halved at
/// both ends (any common factor cancels in the interpolation formula).
pub fn barycentric_weights(n: usize) -> Vec<f64> {
    (0..=n)
        .map(|j| {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            if j == 0 || j == n {
                0.5 * sign
            } else {
                sign
            }
        })
        .collect()
}

/// The differentiation matrix `D` (row-major, `(n + 1) x (n + 1)`) on the points `x` with
/// barycentric weights `w`: `(D f)_i` is the derivative at `x_i` of the interpolant of the
/// values `f_j`. Off the diagonal `D_ij = (w_j / w_i) / (x_i - x_j)`; the diagonal is minus the
/// row sum (exact on constants, which also keeps the round-off small).
pub fn differentiation_matrix(x: &[f64], w: &[f64]) -> Vec<f64> {
    let m = x.len();
    let mut d = vec![0.0; m * m];
    for i in 0..m {
        let mut sum = 0.0;
        for j in 0..m {
            if i != j {
                let v = (w[j] / w[i]) / (x[i] - x[j]);
                d[i * m + j] = v;
                sum += v;
            }
        }
        d[i * m + i] = -sum;
    }
    d
}

/// The barycentric coefficients `c_j = (w_j / (x - x_j)) / sum_k w_k / (x - x_k)` of the
/// interpolant at `x` (written into `out`, one per point): the interpolated value of any data
/// `f` on the points is `sum_j c_j f_j`. At a point itself, the unit vector.
pub fn interpolation_row(x: f64, points: &[f64], weights: &[f64], out: &mut [f64]) {
    let mut den = 0.0;
    for (j, ((c, &xj), &wj)) in out.iter_mut().zip(points).zip(weights).enumerate() {
        let dx = x - xj;
        if dx == 0.0 {
            out.iter_mut().for_each(|c| *c = 0.0);
            out[j] = 1.0;
            return;
        }
        *c = wj / dx;
        den += *c;
    }
    let scale = 1.0 / den;
    out.iter_mut().for_each(|c| *c *= scale);
}

/// `cos(r pi / n)` for `r = 0..2n`: the table of [`coefficient`].
pub fn cos_table(n: usize) -> Vec<f64> {
    let nf = n.max(1) as f64;
    (0..2 * n.max(1))
        .map(|r| (std::f64::consts::PI * r as f64 / nf).cos())
        .collect()
}

/// The Chebyshev coefficient `a_k` (`0 <= k <= n`) of the interpolant of the values `f_j` on
/// the `n + 1` Lobatto points of [`lobatto_points`], `p(x) = sum_k a_k T_k(x)`, read through
/// `value(j)`: `a_k = (2 / n) sum_j'' f_j T_k(x_j)` (ends of the sum halved, and `a_0`, `a_n`
/// halved too), with `T_k(x_j) = (-1)^k cos(k j pi / n)` for the ascending points; the cosines
/// are read from `table = cos_table(n)`.
pub fn coefficient(k: usize, n: usize, table: &[f64], value: impl Fn(usize) -> f64) -> f64 {
    if n == 0 {
        return value(0);
    }
    let nf = n as f64;
    let mut sum = 0.0;
    for j in 0..=n {
        // cos(k j pi / n), with k j reduced mod 2n.
        let t = table[(k * j) % (2 * n)];
        let term = value(j) * t;
        sum += if j == 0 || j == n { 0.5 * term } else { term };
    }
    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
    let a = sign * 2.0 / nf * sum;
    if k == 0 || k == n {
        0.5 * a
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_are_ascending_symmetric_lobatto_points() {
        let x = lobatto_points(8);
        assert_eq!(x.len(), 9);
        assert_eq!(x[0], -1.0);
        assert_eq!(x[8], 1.0);
        assert_eq!(x[4], 0.0);
        for j in 0..=8 {
            assert_eq!(x[j], -x[8 - j]);
            let expected = -(j as f64 * std::f64::consts::PI / 8.0).cos();
            assert!((x[j] - expected).abs() < 1e-15);
        }
    }

    #[test]
    fn differentiation_is_exact_on_polynomials_and_spectral_on_exp() {
        let n = 16;
        let x = lobatto_points(n);
        let w = barycentric_weights(n);
        let d = differentiation_matrix(&x, &w);
        let m = n + 1;
        // Degree 5 < n: exact up to round-off. f = x^5 - 2 x^2, f' = 5 x^4 - 4 x.
        for i in 0..m {
            let df: f64 = (0..m)
                .map(|j| d[i * m + j] * (x[j].powi(5) - 2.0 * x[j] * x[j]))
                .sum();
            assert!(
                (df - (5.0 * x[i].powi(4) - 4.0 * x[i])).abs() < 1e-12,
                "{df}"
            );
        }
        // exp(2x): the error of a degree-16 interpolant is about 2^17 / 17! ~ 4e-10.
        for i in 0..m {
            let df: f64 = (0..m).map(|j| d[i * m + j] * (2.0 * x[j]).exp()).sum();
            let exact = 2.0 * (2.0 * x[i]).exp();
            assert!((df - exact).abs() < 1e-8 * exact, "{df} vs {exact}");
        }
    }

    #[test]
    fn interpolation_and_coefficients_match_closed_forms() {
        let n = 12;
        let x = lobatto_points(n);
        let w = barycentric_weights(n);
        // cos(3 x): the interpolant of degree 12 is within 3^13 / 13! ~ 2.6e-4 / ... of it.
        let f = |t: f64| (3.0 * t).cos();
        let value = |t: f64| {
            let mut row = vec![0.0; n + 1];
            interpolation_row(t, &x, &w, &mut row);
            assert!(
                (row.iter().sum::<f64>() - 1.0).abs() < 1e-14,
                "a partition of unity"
            );
            row.iter().zip(&x).map(|(c, &xj)| c * f(xj)).sum::<f64>()
        };
        for &t in &[-0.93, -0.2, 0.0, 0.41, 0.999] {
            let p = value(t);
            assert!((p - f(t)).abs() < 1e-7, "{p} vs {}", f(t));
        }
        assert_eq!(value(x[3]), f(x[3]));
        // T_k's own values give the unit coefficient vector: T_5 = 16 x^5 - 20 x^3 + 5 x.
        let table = cos_table(n);
        let t5 = |t: f64| 16.0 * t.powi(5) - 20.0 * t.powi(3) + 5.0 * t;
        for k in 0..=n {
            let a = coefficient(k, n, &table, |j| t5(x[j]));
            let expected = if k == 5 { 1.0 } else { 0.0 };
            assert!((a - expected).abs() < 1e-13, "a_{k} = {a}");
        }
        // T_n itself (the end coefficient, halved in the sum and again in a_n).
        let tn = |t: f64| (n as f64 * t.clamp(-1.0, 1.0).acos()).cos();
        assert!((coefficient(n, n, &table, |j| tn(x[j])) - 1.0).abs() < 1e-13);
        assert!(coefficient(0, n, &table, |j| tn(x[j])).abs() < 1e-13);
    }
}
