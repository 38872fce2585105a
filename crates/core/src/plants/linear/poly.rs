//! Real polynomials, highest power first (the `num`/`den` convention of transfer functions).

use crate::linalg::split::Eigenvalue;

/// `p` without its leading zeros (empty for the zero polynomial).
pub fn trim(p: &[f64]) -> &[f64] {
    let first = p.iter().position(|&c| c != 0.0).unwrap_or(p.len());
    &p[first..]
}

/// `p(x)` by Horner's rule.
pub fn eval(p: &[f64], x: f64) -> f64 {
    p.iter().fold(0.0, |acc, &c| acc * x + c)
}

/// The product `p q`.
pub fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    if p.is_empty() || q.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, &a) in p.iter().enumerate() {
        for (j, &b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// The monic real polynomial with the given roots (complex roots in conjugate pairs; the
/// imaginary parts of the product are dropped).
pub fn from_roots(roots: &[Eigenvalue]) -> Vec<f64> {
    // Complex arithmetic on (re, im) pairs.
    let mut p: Vec<(f64, f64)> = vec![(1.0, 0.0)];
    for r in roots {
        let mut next = vec![(0.0, 0.0); p.len() + 1];
        for (i, &(a, b)) in p.iter().enumerate() {
            next[i].0 += a;
            next[i].1 += b;
            // - r * (a + jb)
            next[i + 1].0 -= r.re * a - r.im * b;
            next[i + 1].1 -= r.re * b + r.im * a;
        }
        p = next;
    }
    p.into_iter().map(|(a, _)| a).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_roots() {
        // (s + 1)(s + 2)(s + 3) = s^3 + 6 s^2 + 11 s + 6.
        let p = mul(&mul(&[1.0, 1.0], &[1.0, 2.0]), &[1.0, 3.0]);
        assert_eq!(p, vec![1.0, 6.0, 11.0, 6.0]);
        let roots = [-1.0, -2.0, -3.0].map(|re| Eigenvalue { re, im: 0.0 });
        assert_eq!(from_roots(&roots), p);
        // (s - (1+2j))(s - (1-2j)) = s^2 - 2 s + 5.
        let pair = [
            Eigenvalue { re: 1.0, im: 2.0 },
            Eigenvalue { re: 1.0, im: -2.0 },
        ];
        assert_eq!(from_roots(&pair), vec![1.0, -2.0, 5.0]);
        assert_eq!(eval(&p, 2.0), 60.0);
        assert_eq!(trim(&[0.0, 0.0, 1.0, 0.0]), &[1.0, 0.0]);
        assert!(trim(&[0.0, 0.0]).is_empty());
    }
}
