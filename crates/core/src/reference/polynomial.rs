//! Rest-to-rest polynomials of any smoothness.

use serde::{Deserialize, Serialize};

use super::{check_transition, Reference, ReferenceError};
use crate::system::{Jet, MAX_ORDER};

/// The highest smoothness offered (degree `2 MAX_SMOOTHNESS + 1`).
pub const MAX_SMOOTHNESS: usize = MAX_ORDER;

/// The rest-to-rest polynomial of smoothness `k`: `y_d = start + h p_k(s)`,
/// `s = (t - t0) / (tf - t0)`, with
///
/// ```text
/// p_k(s) = s^(k+1) sum_{j=0..k} C(k+j, j) (1-s)^j = I_s(k+1, k+1)
/// ```
///
/// the polynomial of degree `2k + 1` with `p(0) = 0`, `p(1) = 1` and `k` vanishing derivatives
/// at both ends (the regularised incomplete beta function), so `y_d` is `C^k`: its
/// `(k+1)`-th derivative jumps at `t0` and `tf`. `k = 1` is the cubic `3 s^2 - 2 s^3`, `k = 2`
/// the quintic, `k = 3` the septic `35 s^4 - 84 s^5 + 70 s^6 - 20 s^7`.
///
/// Evaluated without cancellation: `p_k` as the sum of positive terms above, its derivatives
/// from `p_k'(s) = s^k (1-s)^k / B(k+1, k+1)` by Leibniz's rule.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(from = "Fields", into = "Fields")]
pub struct RestToRest {
    t0: f64,
    tf: f64,
    start: f64,
    height: f64,
    smoothness: usize,
    /// Monomial coefficients of `p_k^(m)`, `m = 0..=TABLE_ORDERS - 1` (for `k <= TABLE_MAX`).
    table: [[f64; TABLE_LEN]; TABLE_ORDERS],
}

/// The smoothness up to which [`RestToRest`] evaluates by its coefficient table (Horner on
/// `[0, 1/2]`, folded by symmetry: within `1e-13` of the general routine, scaled by `1 + |p^(m)|`);
/// above, by the sums
/// of positive terms and Leibniz's rule.
const TABLE_MAX: usize = 4;
/// Derivatives tabulated (higher ones use the general routine).
const TABLE_ORDERS: usize = 4;
/// Coefficients per row (degree `2 TABLE_MAX + 1`).
const TABLE_LEN: usize = 2 * TABLE_MAX + 2;

/// The serialised fields of a [`RestToRest`].
#[derive(Serialize, Deserialize)]
struct Fields {
    t0: f64,
    tf: f64,
    start: f64,
    height: f64,
    smoothness: usize,
}

impl From<Fields> for RestToRest {
    fn from(f: Fields) -> Self {
        Self::build(f.t0, f.tf, f.start, f.height, f.smoothness)
    }
}

impl From<RestToRest> for Fields {
    fn from(r: RestToRest) -> Self {
        Fields {
            t0: r.t0,
            tf: r.tf,
            start: r.start,
            height: r.height,
            smoothness: r.smoothness,
        }
    }
}

impl PartialEq for RestToRest {
    fn eq(&self, other: &Self) -> bool {
        (self.t0, self.tf, self.start, self.height, self.smoothness)
            == (
                other.t0,
                other.tf,
                other.start,
                other.height,
                other.smoothness,
            )
    }
}

impl RestToRest {
    /// The move from `start` to `start + height` over `[t0, tf]`, `C^smoothness`.
    ///
    /// # Errors
    /// [`ReferenceError::NonFinite`], [`ReferenceError::EmptyTransition`], or
    /// [`ReferenceError::OutOfRange`] for a smoothness outside `1..=15`.
    pub fn new(
        t0: f64,
        tf: f64,
        start: f64,
        height: f64,
        smoothness: usize,
    ) -> Result<Self, ReferenceError> {
        check_transition(t0, tf, start, height)?;
        if !(1..=MAX_SMOOTHNESS).contains(&smoothness) {
            return Err(ReferenceError::OutOfRange {
                name: "smoothness",
                value: smoothness as f64,
                reason: "must be between 1 and 15",
            });
        }
        Ok(Self::build(t0, tf, start, height, smoothness))
    }

    /// The value with its coefficient table (the fields already checked).
    fn build(t0: f64, tf: f64, start: f64, height: f64, smoothness: usize) -> Self {
        let mut table = [[0.0; TABLE_LEN]; TABLE_ORDERS];
        let k = smoothness;
        if k <= TABLE_MAX {
            // p_k(s) = s^(k+1) sum_j C(k+j, j) (1 - s)^j, expanded: exact integers.
            let mut binom = 1.0; // C(k+j, j)
            for j in 0..=k {
                // (1 - s)^j = sum_i C(j, i) (-1)^i s^i
                let mut c = 1.0;
                for i in 0..=j {
                    let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                    table[0][k + 1 + i] += binom * sign * c;
                    c = c * (j - i) as f64 / (i + 1) as f64;
                }
                binom = binom * (k + j + 1) as f64 / (j + 1) as f64;
            }
            for m in 1..TABLE_ORDERS {
                for i in 0..TABLE_LEN - 1 {
                    table[m][i] = table[m - 1][i + 1] * (i + 1) as f64;
                }
            }
        }
        Self {
            t0,
            tf,
            start,
            height,
            smoothness,
            table,
        }
    }

    /// The septic (`k = 3`, `C^3`) move.
    ///
    /// # Errors
    /// As [`RestToRest::new`].
    pub fn septic(t0: f64, tf: f64, start: f64, height: f64) -> Result<Self, ReferenceError> {
        Self::new(t0, tf, start, height, 3)
    }

    /// `(t0, tf, start, height)`.
    pub fn fields(&self) -> (f64, f64, f64, f64) {
        (self.t0, self.tf, self.start, self.height)
    }

    /// [`shape`](Self::shape) from the coefficient table (`k <= TABLE_MAX`, `order <
    /// TABLE_ORDERS`): Horner's rule at `min(s, 1 - s)`, with `p(s) = 1 - p(1 - s)` and
    /// `p^(m)(s) = (-1)^(m+1) p^(m)(1 - s)`.
    #[inline]
    fn shape_table(&self, s: f64, order: usize, out: &mut [f64]) {
        let fold = s > 0.5;
        let x = if fold { 1.0 - s } else { s };
        let degree = 2 * self.smoothness + 1;
        for (m, slot) in out.iter_mut().enumerate().take(order + 1) {
            let row = &self.table[m];
            let mut acc = 0.0;
            for &a in row[..=degree - m].iter().rev() {
                acc = acc * x + a;
            }
            *slot = match (fold, m) {
                (false, _) => acc,
                (true, 0) => 1.0 - acc,
                (true, m) if m % 2 == 1 => acc,
                (true, _) => -acc,
            };
        }
    }

    /// The normalised shape `p_k(s)` and its derivatives `p_k^(m)(s)`, `m = 0..=order`, for
    /// `s in [0, 1]`.
    #[inline]
    fn shape(&self, s: f64, order: usize, out: &mut [f64]) {
        if self.smoothness <= TABLE_MAX && order < TABLE_ORDERS {
            return self.shape_table(s, order, out);
        }
        self.shape_general(s, order, out);
    }

    /// [`shape`](Self::shape) for any smoothness and order: `p_k` as the sum of positive terms,
    /// its derivatives by Leibniz's rule.
    #[inline]
    fn shape_general(&self, s: f64, order: usize, out: &mut [f64]) {
        let k = self.smoothness;
        let u = 1.0 - s;
        // Powers s^0..s^(k+1) and u^0..u^k, by repeated multiplication.
        let mut sp = [1.0; MAX_SMOOTHNESS + 2];
        let mut up = [1.0; MAX_SMOOTHNESS + 1];
        for j in 1..=k {
            sp[j] = sp[j - 1] * s;
            up[j] = up[j - 1] * u;
        }
        sp[k + 1] = sp[k] * s;
        // p_k(s) = s^(k+1) sum_j C(k+j, j) u^j, all terms positive.
        let mut sum = 0.0;
        let mut binom = 1.0; // C(k+j, j)
        for (j, uj) in up.iter().enumerate().take(k + 1) {
            sum += binom * uj;
            binom = binom * (k + j + 1) as f64 / (j + 1) as f64;
        }
        out[0] = sp[k + 1] * sum;
        if order == 0 {
            return;
        }
        // p' = c s^k u^k, c = (2k+1)! / (k!)^2; p^(m) = c d^(m-1)/ds^(m-1) [s^k u^k] by Leibniz:
        // sum_i C(n, i) (k!/(k-i)!) s^(k-i) (-1)^(n-i) (k!/(k-n+i)!) u^(k-n+i), n = m - 1.
        let mut c = (2 * k + 1) as f64;
        for i in 1..=k {
            c *= (k + i) as f64 / i as f64;
        }
        // falling[i] = k! / (k - i)!.
        let mut falling = [0.0; MAX_SMOOTHNESS + 1];
        falling[0] = 1.0;
        for i in 1..=k {
            falling[i] = falling[i - 1] * (k - i + 1) as f64;
        }
        for (m, slot) in out.iter_mut().enumerate().take(order + 1).skip(1) {
            let n = m - 1;
            let mut acc = 0.0;
            let mut binom_n = 1.0; // C(n, i)
            for i in 0..=n {
                let j = n - i;
                if i <= k && j <= k {
                    let term = binom_n * falling[i] * sp[k - i] * falling[j] * up[k - j];
                    acc += if j % 2 == 0 { term } else { -term };
                }
                binom_n = binom_n * (n - i) as f64 / (i + 1) as f64;
            }
            *slot = c * acc;
        }
    }
}

impl Reference for RestToRest {
    #[inline]
    fn jet(&self, t: f64, order: usize) -> Jet {
        let order = order.min(MAX_ORDER);
        if t <= self.t0 {
            return Jet::constant(self.start, order);
        }
        if t >= self.tf {
            return Jet::constant(self.start + self.height, order);
        }
        let dur = self.tf - self.t0;
        let s = (t - self.t0) / dur;
        Jet::from_fn(order, |v| {
            self.shape(s, order, v);
            v[0] = self.start + self.height * v[0];
            let mut scale = 1.0;
            for slot in v.iter_mut().skip(1) {
                scale *= dur;
                *slot = self.height * *slot / scale;
            }
        })
    }

    fn max_order(&self) -> usize {
        MAX_ORDER
    }

    /// A polynomial of degree `2 k + 1` on the transition.
    fn polynomial_degree(&self) -> Option<usize> {
        Some(2 * self.smoothness + 1)
    }

    #[inline]
    fn y(&self, t: f64) -> f64 {
        if t <= self.t0 {
            return self.start;
        }
        if t >= self.tf {
            return self.start + self.height;
        }
        let mut v = [0.0];
        self.shape((t - self.t0) / (self.tf - self.t0), 0, &mut v);
        self.start + self.height * v[0]
    }

    /// Batched: one fixed-length Horner pass per sample over the coefficient table (the
    /// samples are independent, so the loop pipelines).
    fn sample_uniform(&self, t_first: f64, dt: f64, count: usize, out: &mut Vec<f64>) {
        if self.smoothness > TABLE_MAX {
            out.extend((0..count).map(|k| self.y(t_first + k as f64 * dt)));
            return;
        }
        let row = &self.table[0];
        let (t0, tf, start, height) = (self.t0, self.tf, self.start, self.height);
        let inv = 1.0 / (tf - t0);
        out.extend((0..count).map(|k| {
            let t = t_first + k as f64 * dt;
            let s = ((t - t0) * inv).clamp(0.0, 1.0);
            let fold = s > 0.5;
            let x = if fold { 1.0 - s } else { s };
            let mut acc = 0.0;
            for a in row.iter().rev() {
                acc = acc * x + a;
            }
            let p = if fold { 1.0 - acc } else { acc };
            if t <= t0 {
                start
            } else if t >= tf {
                start + height
            } else {
                start + height * p
            }
        }));
    }

    fn smoothness(&self) -> usize {
        self.smoothness
    }

    fn breakpoints(&self, order: usize) -> Vec<f64> {
        if order > self.smoothness {
            vec![self.t0, self.tf]
        } else {
            Vec::new()
        }
    }

    fn rest(&self) -> (f64, f64) {
        (self.start, self.start + self.height)
    }

    fn transition(&self) -> (f64, f64) {
        (self.t0, self.tf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn septic_is_the_familiar_polynomial_with_its_derivatives() {
        let tr = RestToRest::septic(0.5, 1.7, -0.3, 1.4).unwrap();
        let p = |s: f64| 35.0 * s.powi(4) - 84.0 * s.powi(5) + 70.0 * s.powi(6) - 20.0 * s.powi(7);
        let dp =
            |s: f64| 140.0 * s.powi(3) - 420.0 * s.powi(4) + 420.0 * s.powi(5) - 140.0 * s.powi(6);
        let ddp =
            |s: f64| 420.0 * s * s - 1680.0 * s.powi(3) + 2100.0 * s.powi(4) - 840.0 * s.powi(5);
        let d3p = |s: f64| 840.0 * s - 5040.0 * s * s + 8400.0 * s.powi(3) - 4200.0 * s.powi(4);
        let d7p = -20.0 * 5040.0;
        for k in 1..20 {
            let t = 0.5 + 1.2 * k as f64 / 20.0;
            let s = (t - 0.5) / 1.2;
            let j = tr.jet(t, 8);
            assert!((j.y() - (-0.3 + 1.4 * p(s))).abs() < 1e-14);
            assert!((j.d(1) - 1.4 * dp(s) / 1.2).abs() < 1e-12);
            assert!((j.d(2) - 1.4 * ddp(s) / 1.2f64.powi(2)).abs() < 1e-11);
            assert!((j.d(3) - 1.4 * d3p(s) / 1.2f64.powi(3)).abs() < 1e-10);
            assert!((j.d(7) - 1.4 * d7p / 1.2f64.powi(7)).abs() < 1e-6 * d7p.abs());
            assert_eq!(j.d(8), 0.0);
        }
    }

    #[test]
    fn every_smoothness_is_rest_to_rest_and_ck_at_the_ends() {
        for k in 1..=MAX_SMOOTHNESS {
            let tr = RestToRest::new(0.0, 1.0, 1.0, 2.0, k).unwrap();
            // The (k+1)-th derivative at the ends, height (2k+1)! / k!, by hand
            // (p' = s^k (1-s)^k / B(k+1, k+1), and d^k/ds^k s^k = k!).
            let jump: f64 = 2.0 * (k + 1..=2 * k + 1).map(|v| v as f64).product::<f64>();
            let eps = 1e-6;
            let a = tr.jet(eps, MAX_ORDER);
            let b = tr.jet(1.0 - eps, MAX_ORDER);
            assert!(
                (a.y() - 1.0).abs() < 1e-5 && (b.y() - 3.0).abs() < 1e-5,
                "k = {k}"
            );
            // The d-th derivative vanishes like eps^(k+1-d): k derivatives vanish at the ends.
            for d in 1..=k {
                let bound = 2.0 * jump * eps.powi((k + 1 - d) as i32);
                assert!(
                    a.d(d).abs() < bound && b.d(d).abs() < bound,
                    "k = {k}, d = {d}: {} {}",
                    a.d(d),
                    b.d(d)
                );
            }
            // The (k+1)-th does not: it jumps there (where a jet holds it).
            if k < MAX_ORDER {
                assert!(
                    (a.d(k + 1) - jump).abs() < 1e-3 * jump,
                    "k = {k}: {} vs {jump}",
                    a.d(k + 1)
                );
            }
            assert!(
                (tr.y(0.5) - 2.0).abs() < 1e-13,
                "symmetric about the middle"
            );
            assert_eq!(tr.breakpoints(k), Vec::<f64>::new());
            assert_eq!(tr.breakpoints(k + 1), vec![0.0, 1.0]);
        }
    }

    #[test]
    fn derivatives_match_finite_differences_at_high_smoothness() {
        let tr = RestToRest::new(-1.0, 2.0, 0.0, 1.0, 9).unwrap();
        let h = 1e-3;
        for i in 1..30 {
            let t = -1.0 + 3.0 * i as f64 / 30.0;
            let j = tr.jet(t, 12);
            let at = |dt: f64| tr.jet(t + dt, 12);
            let (m2, m1, p1, p2) = (at(-2.0 * h), at(-h), at(h), at(2.0 * h));
            for d in 0..12 {
                // Fourth-order central difference.
                let fd = (m2.d(d) - 8.0 * m1.d(d) + 8.0 * p1.d(d) - p2.d(d)) / (12.0 * h);
                let scale: f64 = (0..=13).map(|k| j.d(k).abs()).fold(1.0, f64::max);
                assert!(
                    (fd - j.d(d + 1)).abs() < 1e-6 * scale,
                    "d{d} at {t}: {fd} vs {}",
                    j.d(d + 1)
                );
            }
        }
    }

    #[test]
    fn the_table_agrees_with_the_general_routine() {
        for k in 1..=TABLE_MAX {
            let tr = RestToRest::new(0.0, 1.0, 0.0, 1.0, k).unwrap();
            let mut worst = 0.0f64;
            for i in 0..=200 {
                let s = i as f64 / 200.0;
                let (mut a, mut b) = ([0.0; 4], [0.0; 4]);
                tr.shape_table(s, 3, &mut a);
                tr.shape_general(s, 3, &mut b);
                for m in 0..4 {
                    let scale = 1.0 + b[m].abs();
                    worst = worst.max((a[m] - b[m]).abs() / scale);
                }
            }
            assert!(worst < 1e-13, "k = {k}: {worst:e}");
        }
    }

    #[test]
    fn smoothness_is_checked() {
        assert!(matches!(
            RestToRest::new(0.0, 1.0, 0.0, 1.0, 0),
            Err(ReferenceError::OutOfRange {
                name: "smoothness",
                ..
            })
        ));
        assert!(RestToRest::new(0.0, 1.0, 0.0, 1.0, 16).is_err());
    }
}
