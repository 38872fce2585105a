//! A reference from samples: the interpolating spline of odd degree `2m + 1` through
//! `(t_i, y_i)`, at rest at both ends.
//!
//! On each interval the spline is the polynomial of degree `2m + 1` fixed by the values and the
//! first `m` derivatives at both knots (Hermite data). The derivatives at the interior knots
//! are the unknowns; continuity of the derivatives `m + 1 .. 2m` across each interior knot gives
//! `m` equations per knot, a block-tridiagonal system with `m x m` blocks (for the cubic, the
//! familiar tridiagonal one for the slopes). At the first and the last sample the derivatives
//! `1 .. m` vanish: the reference rests at `y_0` before `t_0` and at `y_N` after `t_N`.
//!
//! The spline is `C^(2m)` between the samples and `C^m` at the two ends (where it joins the rest
//! values); the default degree 5 is `C^4` inside, so that a plant of relative degree up to 2 sees
//! no interior breakpoints.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{Reference, ReferenceError};
use crate::system::{Jet, MAX_ORDER};

/// The checks of [`SampledReference::new`].
fn check(t: &[f64], y: &[f64], degree: usize) -> Result<(), ReferenceError> {
    if t.len() != y.len() {
        return Err(ReferenceError::LengthMismatch {
            t: t.len(),
            y: y.len(),
        });
    }
    if degree % 2 == 0 || !(3..=MAX_ORDER).contains(&degree) {
        return Err(ReferenceError::OutOfRange {
            name: "degree",
            value: degree as f64,
            reason: "must be odd, from 3 to 15",
        });
    }
    if t.len() < 2 {
        return Err(ReferenceError::TooFewSamples {
            got: t.len(),
            needed: 2,
            degree,
        });
    }
    for (index, (&ti, &yi)) in t.iter().zip(y).enumerate() {
        for (name, value) in [("t", ti), ("y", yi)] {
            if !value.is_finite() {
                return Err(ReferenceError::NonFiniteSample { index, name, value });
            }
        }
        if index > 0 && ti <= t[index - 1] {
            return Err(ReferenceError::Unsorted {
                index,
                t: ti,
                previous: t[index - 1],
            });
        }
    }
    Ok(())
}

/// The default spline degree (quintic).
pub const DEFAULT_DEGREE: usize = 5;

/// The interpolating spline of odd degree `2m + 1` through samples `(t_i, y_i)`, at rest at
/// both ends: on each interval the polynomial fixed by the values and the first `m` derivatives
/// at its knots, the interior derivatives from the continuity of the derivatives `m + 1 .. 2m`
/// (a block-tridiagonal solve), the derivatives `1 .. m` zero at the first and last sample.
/// `C^(2m)` between the samples, `C^m` where it joins the rest values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SplineFields", into = "SplineFields")]
pub struct SampledReference {
    t: Vec<f64>,
    y: Vec<f64>,
    degree: usize,
    /// Monomial coefficients in `s = (t - t_i) / h_i`, `degree + 1` per interval.
    coef: Vec<f64>,
}

/// The serialised fields of a [`SampledReference`].
#[derive(Serialize, Deserialize)]
struct SplineFields {
    t: Vec<f64>,
    y: Vec<f64>,
    degree: usize,
}

impl TryFrom<SplineFields> for SampledReference {
    type Error = ReferenceError;
    fn try_from(f: SplineFields) -> Result<Self, ReferenceError> {
        SampledReference::new(f.t, f.y, f.degree)
    }
}

impl From<SampledReference> for SplineFields {
    fn from(r: SampledReference) -> Self {
        SplineFields {
            t: r.t,
            y: r.y,
            degree: r.degree,
        }
    }
}

/// How many splines were fitted in this process (for tests that check a front end fits a
/// sampled reference once, not per call).
static FITS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The number of spline fits ([`SampledReference::new`] and [`SampledReference::smoothed`])
/// so far in this process.
pub fn spline_fits() -> usize {
    FITS.load(std::sync::atomic::Ordering::Relaxed)
}

impl SampledReference {
    /// The spline of odd `degree` (3 to 15) through `(t[i], y[i])`, at rest before `t[0]` and
    /// after the last time.
    ///
    /// # Errors
    /// [`ReferenceError::LengthMismatch`], [`ReferenceError::TooFewSamples`] (fewer than 2),
    /// [`ReferenceError::NonFiniteSample`], [`ReferenceError::Unsorted`] (times not strictly
    /// increasing, naming the index), [`ReferenceError::OutOfRange`] for the degree, and
    /// [`ReferenceError::Spline`] where the knot spacing is so uneven that the system is
    /// singular.
    pub fn new(t: Vec<f64>, y: Vec<f64>, degree: usize) -> Result<Self, ReferenceError> {
        check(&t, &y, degree)?;
        let coef = coefficients(&t, &y, degree)?;
        FITS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(Self { t, y, degree, coef })
    }

    /// The spline through the samples smoothed by the Whittaker-Henderson smoother of weight
    /// `lambda`, the samples extended by their rest values at both ends
    /// ([`whittaker_at_rest`](super::smoothing::whittaker_at_rest); 0: the samples themselves). The
    /// reference rests at the first and last smoothed values; [`values`](Self::values) are the
    /// smoothed values.
    ///
    /// # Errors
    /// As [`new`](Self::new); [`ReferenceError::OutOfRange`] for a negative or non-finite
    /// `lambda`.
    pub fn smoothed(
        t: Vec<f64>,
        y: Vec<f64>,
        degree: usize,
        lambda: f64,
    ) -> Result<Self, ReferenceError> {
        check(&t, &y, degree)?;
        let z = super::smoothing::whittaker_at_rest(&t, &y, lambda)?;
        Self::new(t, z, degree)
    }

    /// The quintic spline through the samples.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn quintic(t: Vec<f64>, y: Vec<f64>) -> Result<Self, ReferenceError> {
        Self::new(t, y, DEFAULT_DEGREE)
    }

    /// The sample times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The sample values.
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// The spline's degree.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// `m`: the derivatives `1 .. m` are the Hermite unknowns (and vanish at the ends).
    fn half(&self) -> usize {
        (self.degree - 1) / 2
    }
}

/// `d^q/ds^q s^j` at `s = 1`: `j! / (j - q)!`.
fn falling(j: usize, q: usize) -> f64 {
    if q > j {
        0.0
    } else {
        ((j - q + 1)..=j).map(|v| v as f64).product()
    }
}

/// `G`: the monomial coefficients on `[0, 1]` from the Hermite data
/// `(y(0), y'(0), .., y^(m)(0), y(1), .., y^(m)(1))`.
fn hermite_inverse(m: usize) -> Result<DMatrix<f64>, ReferenceError> {
    let n = 2 * m + 2;
    let h = DMatrix::from_fn(n, n, |row, j| {
        if row <= m {
            if j == row {
                falling(j, j)
            } else {
                0.0
            }
        } else {
            falling(j, row - m - 1)
        }
    });
    h.try_inverse().ok_or_else(|| ReferenceError::Spline {
        reason: format!("the Hermite basis of degree {} is singular", 2 * m + 1),
    })
}

/// The monomial coefficients of every interval.
///
/// The interior knots' Hermite unknowns solve a block-tridiagonal system (`m x m` blocks),
/// eliminated by the block Thomas algorithm with the blocks built as the sweep reaches them:
/// only `b_i^-1 c_i` and `b_i^-1 r_i` are stored, `m (m + 1)` numbers a knot (48 bytes for the
/// quintic; a vector of small matrices per knot took about 600 bytes a sample). Every 65,536
/// knots the sweep asks [`interrupted`](super::interrupted).
fn coefficients(t: &[f64], y: &[f64], degree: usize) -> Result<Vec<f64>, ReferenceError> {
    let m = (degree - 1) / 2;
    let n = t.len() - 1; // intervals
    let g = hermite_inverse(m)?;
    let np = degree + 1;
    // Rows q = m+1..=2m of "derivative q at s = 1" (p1) and "at s = 0" (p0), through G.
    let p1 = DMatrix::<f64>::from_fn(m, np, |r, c| {
        (0..np).map(|j| falling(j, m + 1 + r) * g[(j, c)]).sum()
    });
    let p0 = DMatrix::<f64>::from_fn(m, np, |r, c| {
        let q = m + 1 + r;
        falling(q, q) * g[(q, c)]
    });
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // Scale of the unknowns at knot i: E_ik = hbar_i^k D_ik.
    let hbar = |i: usize| -> f64 {
        if i == 0 {
            h[0]
        } else if i == n {
            h[n - 1]
        } else {
            0.5 * (h[i - 1] + h[i])
        }
    };
    // The scaled unknowns E of the interior knots 1..n-1, m each (0 at both ends).
    let interior = n.saturating_sub(1);
    let mm = m * m;
    let mut bc = vec![0.0; interior * mm]; // b_j^-1 c_j, column-major
    let mut e = vec![0.0; interior * m]; // b_j^-1 r_j, then the solution
    let (mut a, mut b, mut c) = (
        DMatrix::<f64>::zeros(m, m),
        DMatrix::<f64>::zeros(m, m),
        DMatrix::<f64>::zeros(m, m),
    );
    let mut r = DVector::<f64>::zeros(m);
    let singular = |j: usize| ReferenceError::Spline {
        reason: format!("the system is singular at interior knot {}", j + 1),
    };
    for j in 0..interior {
        if j % 65_536 == 65_535 && super::interrupted() {
            return Err(ReferenceError::Interrupted);
        }
        let i = j + 1;
        let (hl, hr) = (h[i - 1], h[i]);
        let scale = hbar(i);
        for row in 0..m {
            let q = (m + 1 + row) as i32;
            // Equation scaled by hbar^q: (scale/hl)^q [P a_L] - (scale/hr)^q [Q a_R] = 0.
            let (fl, fr) = ((scale / hl).powi(q), (scale / hr).powi(q));
            r[row] = -(fl * (p1[(row, 0)] * y[i - 1] + p1[(row, m + 1)] * y[i])
                - fr * (p0[(row, 0)] * y[i] + p0[(row, m + 1)] * y[i + 1]));
            for k in 1..=m {
                let kk = k as i32;
                // D_ik h^k = E_ik (h / hbar_i)^k.
                a[(row, k - 1)] = fl * p1[(row, k)] * (hl / hbar(i - 1)).powi(kk);
                b[(row, k - 1)] = fl * p1[(row, m + 1 + k)] * (hl / scale).powi(kk)
                    - fr * p0[(row, k)] * (hr / scale).powi(kk);
                c[(row, k - 1)] = -fr * p0[(row, m + 1 + k)] * (hr / hbar(i + 1)).powi(kk);
            }
        }
        // b_j <- b_j - a_j (b_(j-1)^-1 c_(j-1)), r_j <- r_j - a_j (b_(j-1)^-1 r_(j-1)).
        if j > 0 {
            let prev = &bc[(j - 1) * mm..j * mm];
            let prev_e = &e[(j - 1) * m..j * m];
            for row in 0..m {
                let mut s = 0.0;
                for k in 0..m {
                    s += a[(row, k)] * prev_e[k];
                }
                r[row] -= s;
                for col in 0..m {
                    let mut s = 0.0;
                    for k in 0..m {
                        s += a[(row, k)] * prev[col * m + k];
                    }
                    b[(row, col)] -= s;
                }
            }
        }
        let lu = b.clone().lu();
        let solved_c = lu.solve(&c).ok_or_else(|| singular(j))?;
        let solved_r = lu.solve(&r).ok_or_else(|| singular(j))?;
        bc[j * mm..(j + 1) * mm].copy_from_slice(solved_c.as_slice());
        e[j * m..(j + 1) * m].copy_from_slice(solved_r.as_slice());
    }
    // Back substitution: x_j = b_j^-1 r_j - b_j^-1 c_j x_(j+1).
    for j in (0..interior.saturating_sub(1)).rev() {
        let (head, tail) = e.split_at_mut((j + 1) * m);
        let next = &tail[..m];
        let x = &mut head[j * m..];
        for row in 0..m {
            let mut s = 0.0;
            for col in 0..m {
                s += bc[j * mm + col * m + row] * next[col];
            }
            x[row] -= s;
        }
    }
    drop(bc);
    // The derivatives at knot i, D_ik = E_ik / hbar_i^k (zero at both ends).
    let derivative = |i: usize, k: usize| -> f64 {
        if i == 0 || i == n {
            0.0
        } else {
            e[(i - 1) * m + k - 1] / hbar(i).powi(k as i32)
        }
    };
    let mut coef: Vec<f64> = Vec::with_capacity(n * np);
    let mut data = DVector::<f64>::zeros(np);
    let mut out = DVector::<f64>::zeros(np);
    for i in 0..n {
        let hi = h[i];
        data[0] = y[i];
        data[m + 1] = y[i + 1];
        for k in 1..=m {
            let hk = hi.powi(k as i32);
            data[k] = hk * derivative(i, k);
            data[m + 1 + k] = hk * derivative(i + 1, k);
        }
        g.mul_to(&data, &mut out);
        coef.extend(out.iter());
    }
    if let Some(bad) = coef.iter().find(|c| !c.is_finite()) {
        return Err(ReferenceError::Spline {
            reason: format!("a coefficient came out as {bad} (degenerate knot spacing)"),
        });
    }
    Ok(coef)
}

impl Reference for SampledReference {
    fn jet(&self, t: f64, order: usize) -> Jet {
        let order = order.min(MAX_ORDER);
        let n = self.t.len() - 1;
        if t <= self.t[0] {
            return Jet::constant(self.y[0], order);
        }
        if t >= self.t[n] {
            return Jet::constant(self.y[n], order);
        }
        let i = self
            .t
            .partition_point(|&ti| ti <= t)
            .saturating_sub(1)
            .min(n - 1);
        let h = self.t[i + 1] - self.t[i];
        let s = (t - self.t[i]) / h;
        let np = self.degree + 1;
        let c = &self.coef[i * np..(i + 1) * np];
        Jet::from_fn(order, |v| {
            let mut scale = 1.0;
            for (q, slot) in v.iter_mut().enumerate().take(order + 1) {
                if q > self.degree {
                    *slot = 0.0;
                    continue;
                }
                // Horner on the q-th derivative's coefficients.
                let mut acc = 0.0;
                for j in (q..np).rev() {
                    acc = acc * s + c[j] * falling(j, q);
                }
                *slot = acc / scale;
                scale *= h;
            }
        })
    }

    fn max_order(&self) -> usize {
        MAX_ORDER
    }

    fn smoothness(&self) -> usize {
        self.half()
    }

    /// A polynomial of the spline's degree between knots.
    fn polynomial_degree(&self) -> Option<usize> {
        Some(self.degree)
    }

    fn breakpoints(&self, order: usize) -> Vec<f64> {
        let n = self.t.len() - 1;
        if order >= self.degree {
            self.t.clone()
        } else if order > self.half() {
            vec![self.t[0], self.t[n]]
        } else {
            Vec::new()
        }
    }

    fn rest(&self) -> (f64, f64) {
        (self.y[0], self.y[self.y.len() - 1])
    }

    fn transition(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fit asks the interrupt check every 65,536 knots and stops when it says so; without
    /// a check (or one that never fires) it finishes, and the check is gone afterwards.
    #[test]
    fn a_fit_stops_when_the_interrupt_check_fires() {
        let n = 200_000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        let y: Vec<f64> = t.iter().map(|x| x * x * (3.0 - 2.0 * x)).collect();
        let asked = std::rc::Rc::new(std::cell::Cell::new(0usize));
        let count = asked.clone();
        let stopped = super::super::with_interrupt(
            move || {
                count.set(count.get() + 1);
                count.get() >= 2
            },
            || SampledReference::new(t.clone(), y.clone(), 5),
        );
        assert_eq!(stopped.unwrap_err(), ReferenceError::Interrupted);
        assert_eq!(asked.get(), 2);
        let fitted = SampledReference::new(t, y, 5).unwrap();
        assert!((fitted.y(0.5) - 0.5).abs() < 1e-12);
    }
    use crate::reference::{PaperTrajectory, RestToRest};

    /// Uneven times: `a + (b - a) * u_i` with a fixed irregular pattern.
    fn uneven(a: f64, b: f64, n: usize) -> Vec<f64> {
        let mut u: Vec<f64> = (0..=n)
            .map(|i| {
                let x = i as f64 / n as f64;
                x + 0.3 * (x * (1.0 - x)) * (7.0 * x).sin()
            })
            .collect();
        u[0] = 0.0;
        u[n] = 1.0;
        u.iter().map(|x| a + (b - a) * x).collect()
    }

    #[test]
    fn a_polynomial_that_is_itself_such_a_spline_is_reproduced() {
        // The rest-to-rest polynomial of degree 2m + 1 is a spline of that degree with the
        // same end conditions: interpolation must return it, on any knots.
        for (degree, k) in [(3, 1), (5, 2), (7, 3), (9, 4)] {
            let truth = RestToRest::new(0.5, 2.0, -0.2, 1.3, k).unwrap();
            for n in [1, 2, 3, 7, 40] {
                let t = uneven(0.5, 2.0, n);
                let y: Vec<f64> = t.iter().map(|&t| truth.y(t)).collect();
                let s = SampledReference::new(t, y, degree).unwrap();
                // Each derivative relative to its own peak over the transition.
                let grid: Vec<f64> = (0..=500).map(|i| 0.3 + 2.0 * i as f64 / 500.0).collect();
                let mut peak = vec![0.0f64; degree + 1];
                let mut err = vec![0.0f64; degree + 1];
                for &tt in &grid {
                    let (a, b) = (s.jet(tt, degree), truth.jet(tt, degree));
                    for q in 0..=degree {
                        peak[q] = peak[q].max(b.d(q).abs());
                        err[q] = err[q].max((a.d(q) - b.d(q)).abs());
                    }
                }
                // Exact but for rounding, which the q-th derivative amplifies as (1/h)^q.
                for q in 0..=degree {
                    let (rel, bound) = (err[q] / peak[q], 1e-12 * (n as f64).powi(q as i32));
                    assert!(
                        rel < bound,
                        "degree {degree}, {n} intervals, order {q}: {rel:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn interpolates_and_converges_at_its_order() {
        // The paper's trajectory is C^2 at its ends only; inside the spline converges as h^6
        // (quintic) in the value. Halving the spacing: error down by about 64.
        let truth = PaperTrajectory::new(0.0, 1.0, 0.0, 1.0).unwrap();
        let err = |n: usize| {
            let t: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
            let y: Vec<f64> = t.iter().map(|&t| truth.y(t)).collect();
            let s = SampledReference::quintic(t.clone(), y.clone()).unwrap();
            for (ti, yi) in t.iter().zip(&y) {
                assert!((s.y(*ti) - yi).abs() < 1e-14);
            }
            (0..=997)
                .map(|i| {
                    let tt = 0.25 + 0.5 * i as f64 / 997.0;
                    (s.y(tt) - truth.y(tt)).abs()
                })
                .fold(0.0f64, f64::max)
        };
        let (e1, e2) = (err(20), err(40));
        let ratio = e1 / e2;
        assert!(
            ratio > 40.0 && ratio < 100.0,
            "{e1:e} -> {e2:e}: ratio {ratio}"
        );
    }

    #[test]
    fn derivatives_match_finite_differences_and_join_the_rest() {
        let t = vec![0.0, 0.3, 0.45, 1.0, 1.2, 2.0];
        let y = vec![0.0, 0.1, 0.5, 0.4, 0.9, 1.0];
        let s = SampledReference::quintic(t, y).unwrap();
        let h = 1e-5;
        for &tt in &[0.1, 0.33, 0.7, 1.5, 1.99] {
            let (jm, j0, jp) = (s.jet(tt - h, 5), s.jet(tt, 5), s.jet(tt + h, 5));
            for q in 0..5 {
                let fd = (jp.d(q) - jm.d(q)) / (2.0 * h);
                let tol = 1e-5 * (1.0 + j0.d(q + 1).abs());
                assert!(
                    (fd - j0.d(q + 1)).abs() < tol,
                    "t {tt} q {q}: {fd} vs {}",
                    j0.d(q + 1)
                );
            }
        }
        // C^4 across the interior knots, C^2 at the ends (derivatives 1, 2 vanish there).
        for &k in &[0.3, 0.45, 1.0, 1.2] {
            let (l, r) = (s.jet(k - 1e-12, 5), s.jet(k + 1e-12, 5));
            for q in 0..=4 {
                assert!(
                    (l.d(q) - r.d(q)).abs() < 1e-6 * (1.0 + l.d(q).abs()),
                    "knot {k} q {q}"
                );
            }
        }
        let end = s.jet(2.0 - 1e-12, 2);
        assert!(end.d(1).abs() < 1e-9 && end.d(2).abs() < 1e-6);
        assert_eq!(s.smoothness(), 2);
        assert_eq!(s.rest(), (0.0, 1.0));
        assert_eq!(s.breakpoints(4), vec![0.0, 2.0]);
        assert_eq!(s.breakpoints(5).len(), 6);
    }

    #[test]
    fn bad_samples_are_named() {
        use ReferenceError as E;
        let r = |t: Vec<f64>, y: Vec<f64>, d| SampledReference::new(t, y, d).unwrap_err();
        assert!(matches!(
            r(vec![0.0, 1.0], vec![0.0], 5),
            E::LengthMismatch { t: 2, y: 1 }
        ));
        assert!(matches!(
            r(vec![0.0], vec![0.0], 5),
            E::TooFewSamples { got: 1, .. }
        ));
        assert!(matches!(
            r(vec![0.0, 2.0, 1.0], vec![0.0; 3], 5),
            E::Unsorted { index: 2, .. }
        ));
        assert!(matches!(
            r(vec![0.0, 1.0, 1.0], vec![0.0; 3], 5),
            E::Unsorted { index: 2, .. }
        ));
        assert!(matches!(
            r(vec![0.0, 1.0], vec![0.0, f64::NAN], 5),
            E::NonFiniteSample {
                index: 1,
                name: "y",
                ..
            }
        ));
        assert!(matches!(
            r(vec![f64::INFINITY, 1.0], vec![0.0, 0.0], 5),
            E::NonFiniteSample {
                index: 0,
                name: "t",
                ..
            }
        ));
        assert!(matches!(
            r(vec![0.0, 1.0], vec![0.0, 1.0], 4),
            E::OutOfRange { .. }
        ));
        assert!(matches!(
            r(vec![0.0, 1.0], vec![0.0, 1.0], 17),
            E::OutOfRange { .. }
        ));
        let msg = r(vec![0.0, 2.0, 1.0], vec![0.0; 3], 5).to_string();
        assert!(
            msg.contains("t[2] = 1") && msg.contains("t[1] = 2"),
            "{msg}"
        );
    }
}
