//! Dormand-Prince 5(4) stepper, Hairer's step-size control and the integration drivers.

use std::convert::Infallible;

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

use super::controller::PiConstants;
use super::driver::{comb, mean_square, piecewise, scaled, Scheme};
use super::{Control, DenseStep, IntegrateError, Options, RawStep, Solution};

// ---------------------------------------------------------------------------------------
// Butcher tableau (Dormand & Prince 1980; coefficients as in Hairer's dopri5.f).
// ---------------------------------------------------------------------------------------

pub(crate) const C2: f64 = 1.0 / 5.0;
pub(crate) const C3: f64 = 3.0 / 10.0;
pub(crate) const C4: f64 = 4.0 / 5.0;
pub(crate) const C5: f64 = 8.0 / 9.0;

pub(crate) const A21: f64 = 1.0 / 5.0;
pub(crate) const A31: f64 = 3.0 / 40.0;
pub(crate) const A32: f64 = 9.0 / 40.0;
pub(crate) const A41: f64 = 44.0 / 45.0;
pub(crate) const A42: f64 = -56.0 / 15.0;
pub(crate) const A43: f64 = 32.0 / 9.0;
pub(crate) const A51: f64 = 19372.0 / 6561.0;
pub(crate) const A52: f64 = -25360.0 / 2187.0;
pub(crate) const A53: f64 = 64448.0 / 6561.0;
pub(crate) const A54: f64 = -212.0 / 729.0;
pub(crate) const A61: f64 = 9017.0 / 3168.0;
pub(crate) const A62: f64 = -355.0 / 33.0;
pub(crate) const A63: f64 = 46732.0 / 5247.0;
pub(crate) const A64: f64 = 49.0 / 176.0;
pub(crate) const A65: f64 = -5103.0 / 18656.0;
/// Row 7 = the 5th-order weights `b` (FSAL; `b2 = b7 = 0`).
pub(crate) const A71: f64 = 35.0 / 384.0;
pub(crate) const A73: f64 = 500.0 / 1113.0;
pub(crate) const A74: f64 = 125.0 / 192.0;
pub(crate) const A75: f64 = -2187.0 / 6784.0;
pub(crate) const A76: f64 = 11.0 / 84.0;

/// Error weights `e = b - b_hat` (5th minus 4th order; `e2 = 0`).
pub(crate) const E1: f64 = 71.0 / 57600.0;
pub(crate) const E3: f64 = -71.0 / 16695.0;
pub(crate) const E4: f64 = 71.0 / 1920.0;
pub(crate) const E5: f64 = -17253.0 / 339200.0;
pub(crate) const E6: f64 = 22.0 / 525.0;
pub(crate) const E7: f64 = -1.0 / 40.0;

/// Dense-output coefficients of Hairer's DOPRI5 (`d2 = 0`).
pub(crate) const D1: f64 = -12715105075.0 / 11282082432.0;
pub(crate) const D3: f64 = 87487479700.0 / 32700410799.0;
pub(crate) const D4: f64 = -10690763975.0 / 1880347072.0;
pub(crate) const D5: f64 = 701980252875.0 / 199316789632.0;
pub(crate) const D6: f64 = -1453857185.0 / 822651844.0;
pub(crate) const D7: f64 = 69997945.0 / 29380423.0;

// Step-size controller (Hairer's defaults).
const SAFE: f64 = 0.9;
/// `1 / fac1` with `fac1 = 0.2`: the step shrinks at most by 5.
const FACC1: f64 = 1.0 / 0.2;
/// `1 / fac2` with `fac2 = 10`: the step grows at most by 10.
const FACC2: f64 = 1.0 / 10.0;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;

// ---------------------------------------------------------------------------------------
// One step
// ---------------------------------------------------------------------------------------

/// Stages of one step needed after it (error estimate, dense output, FSAL).
pub(crate) struct Stages<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    y_new: OVector<f64, D>,
    k3: OVector<f64, D>,
    k4: OVector<f64, D>,
    k5: OVector<f64, D>,
    k6: OVector<f64, D>,
    k7: OVector<f64, D>,
}

/// The six new stages of a step from `(t, y)` with `k1 = f(t, y)` and signed step `h`;
/// `t_new` is the time used for the `c = 1` stages (`t + h`, or exactly `t1` on the
/// last step). `check` sees every rhs value and the new state.
#[inline(always)]
fn stages<D: Dim, F, E, C>(
    f: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    h: f64,
    t_new: f64,
    check: &mut C,
) -> Result<Stages<D>, E>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    C: FnMut(f64, &OVector<f64, D>) -> Result<(), E>,
{
    let t2 = t + C2 * h;
    let k2 = f(t2, &comb(y, h, [A21], [k1]));
    check(t2, &k2)?;
    let t3 = t + C3 * h;
    let k3 = f(t3, &comb(y, h, [A31, A32], [k1, &k2]));
    check(t3, &k3)?;
    let t4 = t + C4 * h;
    let k4 = f(t4, &comb(y, h, [A41, A42, A43], [k1, &k2, &k3]));
    check(t4, &k4)?;
    let t5 = t + C5 * h;
    let k5 = f(t5, &comb(y, h, [A51, A52, A53, A54], [k1, &k2, &k3, &k4]));
    check(t5, &k5)?;
    let k6 = f(
        t_new,
        &comb(y, h, [A61, A62, A63, A64, A65], [k1, &k2, &k3, &k4, &k5]),
    );
    check(t_new, &k6)?;
    let y_new = comb(y, h, [A71, A73, A74, A75, A76], [k1, &k3, &k4, &k5, &k6]);
    check(t_new, &y_new)?;
    let k7 = f(t_new, &y_new);
    check(t_new, &k7)?;
    Ok(Stages {
        y_new,
        k3,
        k4,
        k5,
        k6,
        k7,
    })
}

/// One raw Dormand-Prince 5(4) step (for benchmarks and fixed-step studies).
///
/// Given `y` at `t`, `k1 = f(t, y)` and a signed step `h` (may be negative), returns the
/// 5th-order `y_new` at `t + h`, `k_new = f(t + h, y_new)` (the next step's `k1`, FSAL)
/// and the embedded error estimate `err = y5 - y4`. Six evaluations of `f`; no
/// finiteness checks and no allocation.
#[inline]
pub fn dopri5_step<D: Dim, F>(
    f: &mut F,
    t: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    h: f64,
) -> RawStep<D>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
{
    let mut no_check = |_: f64, _: &OVector<f64, D>| -> Result<(), Infallible> { Ok(()) };
    let Ok(s) = stages(f, t, y, k1, h, t + h, &mut no_check);
    let err = scaled(
        h,
        [E1, E3, E4, E5, E6, E7],
        [k1, &s.k3, &s.k4, &s.k5, &s.k6, &s.k7],
    );
    RawStep {
        y_new: s.y_new,
        k_new: s.k7,
        err,
    }
}

/// The square of the step's RMS error norm (the mean over `count` components).
#[inline(always)]
fn error_norm_sq<D: Dim>(
    h: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    s: &Stages<D>,
    atol: f64,
    rtol: f64,
    count: f64,
) -> f64
where
    DefaultAllocator: Allocator<D>,
{
    let e = scaled(
        h,
        [E1, E3, E4, E5, E6, E7],
        [k1, &s.k3, &s.k4, &s.k5, &s.k6, &s.k7],
    );
    mean_square(&e, y, &s.y_new, atol, rtol, count)
}

/// Dense-output record of an accepted step (Hairer's `CONT` array).
#[inline(always)]
fn dense_step<D: Dim>(
    t: f64,
    h: f64,
    y: &OVector<f64, D>,
    k1: &OVector<f64, D>,
    s: &Stages<D>,
) -> DenseStep<D>
where
    DefaultAllocator: Allocator<D>,
{
    let dim = y.shape_generic().0;
    let mut r2 = OVector::<f64, D>::zeros_generic(dim, U1);
    let mut r3 = OVector::<f64, D>::zeros_generic(dim, U1);
    let mut r4 = OVector::<f64, D>::zeros_generic(dim, U1);
    for i in 0..y.len() {
        let ydiff = s.y_new[i] - y[i];
        let bspl = h * k1[i] - ydiff;
        r2[i] = ydiff;
        r3[i] = bspl;
        r4[i] = ydiff - h * s.k7[i] - bspl;
    }
    let r5 = scaled(
        h,
        [D1, D3, D4, D5, D6, D7],
        [k1, &s.k3, &s.k4, &s.k5, &s.k6, &s.k7],
    );
    DenseStep {
        t_old: t,
        h,
        r: [y.clone(), r2, r3, r4, r5],
    }
}

// ---------------------------------------------------------------------------------------
// The method, for the shared driver
// ---------------------------------------------------------------------------------------

/// Dormand-Prince 5(4) for the shared driver (Hairer's `DOPRI5` controller constants).
pub(crate) struct Dopri5;

impl<D: Dim> Scheme<D, 5> for Dopri5
where
    DefaultAllocator: Allocator<D>,
{
    type Stages = Stages<D>;
    const STAGE_EVALS: usize = 6;
    const ACCEPT_EVALS: usize = 0;
    const DENSE_EVALS: usize = 0;
    const HINIT_ORDER: i32 = 5;
    const CONTROL: PiConstants = PiConstants::new(SAFE, FACC1, FACC2, BETA, EXPO1);

    #[inline(always)]
    fn stages<F, E, C>(
        f: &mut F,
        t: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        h: f64,
        t_new: f64,
        check: &mut C,
    ) -> Result<Stages<D>, E>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
        C: FnMut(f64, &OVector<f64, D>) -> Result<(), E>,
    {
        stages(f, t, y, k1, h, t_new, check)
    }

    #[inline(always)]
    fn ln_error(
        h: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        s: &Stages<D>,
        atol: f64,
        rtol: f64,
        count: f64,
    ) -> f64 {
        0.5 * error_norm_sq(h, y, k1, s, atol, rtol, count).ln()
    }

    #[inline(always)]
    fn y_new(s: &Stages<D>) -> &OVector<f64, D> {
        &s.y_new
    }

    #[inline(always)]
    fn k_new(s: &Stages<D>) -> &OVector<f64, D> {
        &s.k7
    }

    /// Nothing to do: `k7` is part of the error estimate, so `stages` evaluated it.
    #[inline(always)]
    fn fsal<F>(_f: &mut F, _t_new: f64, _s: &mut Stages<D>) -> Result<(), IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    {
        Ok(())
    }

    #[inline(always)]
    fn dense<F>(
        _f: &mut F,
        t: f64,
        h: f64,
        y: &OVector<f64, D>,
        k1: &OVector<f64, D>,
        s: &Stages<D>,
    ) -> Result<DenseStep<D, 5>, IntegrateError>
    where
        F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    {
        Ok(dense_step(t, h, y, k1, s))
    }
}

// ---------------------------------------------------------------------------------------
// Drivers
// ---------------------------------------------------------------------------------------

/// Integrate `y' = f(t, y)` from `(t0, y0)` to `t1` with Dormand-Prince 5(4), restarting at
/// every time of `breaks` strictly between `t0` and `t1`.
///
/// This is the explicit methods' one entry point; [`dop853`](super::dop853) has the same
/// signature and behaviour with the 8(5,3) pair. The state may have a static dimension
/// (`SVector<f64, N>`, no heap allocation per step) or one known at run time (`DVector<f64>`).
///
/// * The direction follows the sign of `t1 - t0` (backward when `t1 < t0`; step options are
///   magnitudes). The run ends exactly on `t1`. See the [module docs](super) for the method and
///   [`Options`] for the settings.
/// * `breaks`: times where the right-hand side is not smooth (`&[]` for none). The integration
///   restarts there with a fresh initial step; `f` is evaluated *one-sidedly* at the ends of
///   each piece that are breaks (the time passed is moved one ulp into the piece), so that a
///   right-hand side that jumps there always sees the branch of the piece being integrated.
/// * `on_step`: a closure `FnMut(&DenseStep) -> Control` called after every accepted step with
///   its dense record (evaluate output times inside the step with [`DenseStep::eval`] without
///   storing the whole solution; [`Control::Stop`] ends the run there with
///   [`Solution::stopped`] set), or [`keep_going`](super::keep_going).
/// * The dense output ([`Solution::dense`]), when [`Options::dense`] keeps it, is the
///   concatenation of the pieces; the stats are their sum.
///
/// # Errors
/// [`IntegrateError::InvalidTolerance`] (bad options), [`IntegrateError::InvalidSpan`],
/// [`IntegrateError::InvalidInitialState`], [`IntegrateError::NonFinite`] (the rhs
/// returned NaN/inf or the state became non-finite), [`IntegrateError::TooManySteps`],
/// [`IntegrateError::StepSizeTooSmall`].
#[allow(clippy::too_many_arguments)]
pub fn dopri5<D: Dim, F, S>(
    f: F,
    t0: f64,
    y0: OVector<f64, D>,
    t1: f64,
    breaks: &[f64],
    opts: &Options,
    on_step: S,
) -> Result<Solution<D, 5>, IntegrateError>
where
    DefaultAllocator: Allocator<D>,
    F: FnMut(f64, &OVector<f64, D>) -> OVector<f64, D>,
    S: FnMut(&DenseStep<D, 5>) -> Control,
{
    piecewise::<Dopri5, D, 5, _, _>(f, t0, y0, t1, breaks, opts, on_step)
}

#[cfg(test)]
mod tests {
    use super::super::driver::check_finite;
    use super::*;
    use nalgebra::{Const, SVector};

    const B: [f64; 7] = [A71, 0.0, A73, A74, A75, A76, 0.0];
    const C: [f64; 7] = [0.0, C2, C3, C4, C5, 1.0, 1.0];

    fn a() -> [[f64; 7]; 7] {
        let mut a = [[0.0; 7]; 7];
        a[1][0] = A21;
        a[2][..2].copy_from_slice(&[A31, A32]);
        a[3][..3].copy_from_slice(&[A41, A42, A43]);
        a[4][..4].copy_from_slice(&[A51, A52, A53, A54]);
        a[5][..5].copy_from_slice(&[A61, A62, A63, A64, A65]);
        a[6][..6].copy_from_slice(&[A71, 0.0, A73, A74, A75, A76]);
        a
    }

    #[test]
    fn tableau_row_sums_equal_nodes() {
        let a = a();
        for i in 0..7 {
            let s: f64 = a[i].iter().sum();
            assert!((s - C[i]).abs() < 1e-14, "row {i}: {s} vs {}", C[i]);
        }
    }

    #[test]
    fn fifth_order_conditions() {
        let a = a();
        // Quadrature conditions sum b c^(q-1) = 1/q, q = 1..5.
        for q in 1..=5 {
            let s: f64 = (0..7).map(|i| B[i] * C[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "q = {q}: {s}");
        }
        // A few non-quadrature conditions: b A c = 1/6, b A c^2 = 1/12, b c A c = 1/8,
        // b A A c = 1/24, b A c^3 = 1/20.
        let ac = |p: i32| -> Vec<f64> {
            (0..7)
                .map(|i| (0..7).map(|j| a[i][j] * C[j].powi(p)).sum())
                .collect()
        };
        let dot = |u: &[f64], v: &[f64]| -> f64 { u.iter().zip(v).map(|(x, y)| x * y).sum() };
        let ac1 = ac(1);
        assert!((dot(&B, &ac1) - 1.0 / 6.0).abs() < 1e-14);
        assert!((dot(&B, &ac(2)) - 1.0 / 12.0).abs() < 1e-14);
        let bc: Vec<f64> = (0..7).map(|i| B[i] * C[i]).collect();
        assert!((dot(&bc, &ac1) - 1.0 / 8.0).abs() < 1e-14);
        let aac: Vec<f64> = (0..7)
            .map(|i| (0..7).map(|j| a[i][j] * ac1[j]).sum())
            .collect();
        assert!((dot(&B, &aac) - 1.0 / 24.0).abs() < 1e-14);
        assert!((dot(&B, &ac(3)) - 1.0 / 20.0).abs() < 1e-14);
    }

    #[test]
    fn embedded_fourth_order_weights() {
        // b_hat = b - e must satisfy the order-4 quadrature conditions but not order 5.
        let e = [E1, 0.0, E3, E4, E5, E6, E7];
        let bh: Vec<f64> = (0..7).map(|i| B[i] - e[i]).collect();
        for q in 1..=4 {
            let s: f64 = (0..7).map(|i| bh[i] * C[i].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-14, "q = {q}: {s}");
        }
        let s5: f64 = (0..7).map(|i| bh[i] * C[i].powi(4)).sum();
        assert!((s5 - 0.2).abs() > 1e-6);
    }

    /// The continuous extension integrates polynomials of degree <= 3 exactly at any
    /// theta (quadrature conditions of order 4 for the dense weights b_i(theta)).
    #[test]
    fn dense_output_exact_for_cubic_quadrature() {
        let g = |t: f64| 1.0 - 2.0 * t + 3.0 * t * t - 4.0 * t * t * t;
        let gi = |t: f64| t - t * t + t * t * t - t.powi(4);
        let mut f = |t: f64, _: &SVector<f64, 1>| SVector::<f64, 1>::new(g(t));
        for &(t, h) in &[(0.3, 0.7), (1.0, -0.4)] {
            let y = SVector::<f64, 1>::new(gi(t));
            let k1 = f(t, &y);
            let mut check = check_finite::<Const<1>>;
            let Ok(s) = stages(&mut f, t, &y, &k1, h, t + h, &mut check) else {
                panic!("finite")
            };
            let d = dense_step(t, h, &y, &k1, &s);
            for j in 0..=10 {
                let theta = j as f64 / 10.0;
                let tt = t + theta * h;
                let v = d.eval(tt)[0];
                assert!(
                    (v - gi(tt)).abs() < 1e-13,
                    "theta {theta}: {v} vs {}",
                    gi(tt)
                );
            }
        }
    }

    #[test]
    fn raw_step_error_estimate_is_y5_minus_y4() {
        // For y' = t^4 the 5th-order solution is exact, so err = exact - y4 and
        // y4 = y_new - err must miss the quadrature of t^4 by a multiple of h^5.
        let mut f = |t: f64, _: &SVector<f64, 1>| SVector::<f64, 1>::new(t.powi(4));
        let y = SVector::<f64, 1>::new(0.0);
        let k1 = f(0.0, &y);
        let h = 0.5;
        let s = dopri5_step(&mut f, 0.0, &y, &k1, h);
        let exact = h.powi(5) / 5.0;
        assert!((s.y_new[0] - exact).abs() < 1e-15);
        let y4 = s.y_new[0] - s.err[0];
        assert!((y4 - exact).abs() > 1e-6);
        assert_eq!(s.k_new[0], h.powi(4));
    }

    #[test]
    fn controller_constants() {
        assert!((EXPO1 - 0.17).abs() < 1e-15);
        assert_eq!((FACC1, FACC2), (5.0, 0.1));
    }
}
