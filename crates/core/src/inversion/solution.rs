//! The stable inverse: the dense desired state and nominal input, for every time (tails
//! outside the window), with diagnostics.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OMatrix, OVector, U1};

use super::cheb_dense::ChebDense;
use super::error::InversionError;
use super::grid::{is_uniform_grid, named_grid, round_grid};
use super::monitor::Termination;
use super::options::{Integrator, Method};
use crate::integrate::DenseSolution;
use crate::reference::Reference;
use crate::system::{Jet, NormalForm, SystemError};

/// How many roundings of the closed form (the scale `StableInverse::linear_inputs` returns)
/// the affine input map may differ from the general evaluation by: the map steps each free
/// response up to eight times between direct evaluations, the general evaluation sums the same
/// terms in another order.
const MAP_ROUNDINGS: f64 = 32.0;

/// One half of the split solution (`z1` or `z2`): the dense output of a sweep, zero outside its
/// span (step 1 of the paper: `z1^0 = 0`).
#[derive(Debug, Clone)]
pub struct Half<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    pub(crate) dense: HalfDense<D>,
    /// The value outside the sweep's span (zero, or for the paper's method the unstable
    /// coordinates of the final equilibrium after `tf`).
    pub(crate) outside: OVector<f64, D>,
}

/// The dense output of a sweep, by integrator.
#[derive(Debug, Clone)]
pub(crate) enum HalfDense<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// No sweep: zero everywhere.
    Zero,
    /// A DOPRI5 sweep (4th-order extension).
    Rk45(DenseSolution<D, 5>),
    /// A DOP853 sweep (7th-order extension).
    Dop853(DenseSolution<D, 8>),
    /// The spectral method's piecewise Chebyshev interpolant (all components).
    Chebyshev(ChebDense<D>),
    /// The exponential convolution's piecewise Chebyshev interpolant of all components of `z`
    /// (both halves share it; [`Method::Modal`]).
    Modal(std::sync::Arc<ChebDense<D>>),
    /// The exponential convolution in closed form for a piecewise-polynomial reference (all
    /// components; both halves share it; [`Method::Modal`]).
    Exact(std::sync::Arc<crate::plants::linear::exact::Polynomial>),
}

impl<D: Dim> Half<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// Zero everywhere, on states of dimension `dim`.
    pub fn zero(dim: D) -> Self {
        Self {
            dense: HalfDense::Zero,
            outside: OVector::<f64, D>::zeros_generic(dim, U1),
        }
    }

    /// Number of integration steps stored (0 for [`Half::zero`]; the number of pieces for the
    /// spectral method).
    pub fn len(&self) -> usize {
        match &self.dense {
            HalfDense::Zero => 0,
            HalfDense::Rk45(d) => d.len(),
            HalfDense::Dop853(d) => d.len(),
            HalfDense::Chebyshev(d) => d.len(),
            HalfDense::Modal(d) => d.len(),
            HalfDense::Exact(d) => d.len(),
        }
    }

    /// `true` for [`Half::zero`].
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The largest `|z_i|`, `i in range`, over the states at the sweep's step starts (a cheap
    /// estimate of the half's size; zero for [`Half::zero`]).
    pub fn max_abs(&self, range: std::ops::Range<usize>) -> f64 {
        let scan = |states: &mut dyn Iterator<Item = &OVector<f64, D>>| {
            states.fold(0.0f64, |m, z| {
                range.clone().fold(m, |m, i| m.max(z[i].abs()))
            })
        };
        match &self.dense {
            HalfDense::Zero => 0.0,
            HalfDense::Rk45(d) => scan(&mut d.steps().iter().map(|s| &s.r[0])),
            HalfDense::Dop853(d) => scan(&mut d.steps().iter().map(|s| &s.r[0])),
            HalfDense::Chebyshev(d) => d.max_abs(range),
            HalfDense::Modal(d) => d.max_abs(range),
            HalfDense::Exact(d) => d.max_abs(range),
        }
    }

    /// The sweep's state at `t` (all components), or its outside value (zero unless said
    /// otherwise) outside its span.
    #[inline(always)]
    pub fn at(&self, t: f64, hint: &mut usize) -> OVector<f64, D> {
        match &self.dense {
            HalfDense::Rk45(d) => d.get_hint(t, hint),
            HalfDense::Dop853(d) => d.get_hint(t, hint),
            HalfDense::Chebyshev(d) => d.get_hint(t, hint),
            HalfDense::Modal(d) => d.get_hint(t, hint),
            HalfDense::Exact(d) => {
                let mut z = DVector::zeros(self.outside.len());
                d.at(t, hint, &mut z);
                Some(OVector::<f64, D>::from_iterator_generic(
                    self.outside.shape_generic().0,
                    U1,
                    z.iter().copied(),
                ))
            }
            HalfDense::Zero => None,
        }
        .unwrap_or_else(|| self.outside.clone())
    }
}

/// Cursors for fast, nearly monotone evaluation of a [`StableInverse`].
#[derive(Debug, Clone, Copy, Default)]
pub struct EvalHint {
    stable: usize,
    unstable: usize,
}

/// The desired state and nominal input at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct DesiredPoint<X: Dim, W: Dim>
where
    DefaultAllocator: Allocator<X> + Allocator<W>,
{
    /// Time.
    pub t: f64,
    /// `(y_d, .., y_d^(r))`.
    pub jet: Jet,
    /// Internal state `w_d` (`(eta_d, eta_d')` for a mechanical plant).
    pub w: OVector<f64, W>,
    /// Full desired state `x_d` (`(psi_d, psi_d')` for the robot), equation (21).
    pub x: OVector<f64, X>,
    /// Nominal input `u_d`, equation (22).
    pub u: f64,
}

/// The desired point of a system `S`.
pub type PointOf<S> = DesiredPoint<<S as crate::system::Plant>::State, <S as NormalForm>::Internal>;

/// Samples of a stable inverse on a grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples<X: Dim, W: Dim>
where
    DefaultAllocator: Allocator<X> + Allocator<W>,
{
    /// Times.
    pub t: Vec<f64>,
    /// Desired output.
    pub yd: Vec<f64>,
    /// Internal states.
    pub w: Vec<OVector<f64, W>>,
    /// Full desired states.
    pub x: Vec<OVector<f64, X>>,
    /// Nominal inputs.
    pub u: Vec<f64>,
}

/// The bounded solution outside the window, along the linearised manifold: `w(t) = w* + V
/// e^{A (t - t_edge)} z` with `V` a basis of the invariant subspace (the unstable one before the
/// window, the stable one after it) and `A` the zero dynamics on it.
#[derive(Debug, Clone)]
pub(crate) struct Tail {
    /// The equilibrium `w*` of the rest output on this side.
    pub(crate) w_eq: DVector<f64>,
    /// `V` (`NW x m`).
    pub(crate) basis: DMatrix<f64>,
    /// `A` (`m x m`).
    pub(crate) block: DMatrix<f64>,
    /// The sizes of `A`'s diagonal blocks (1 for a real eigenvalue, 2 for a complex pair, the
    /// side's dimension for a clustered side: `Split::blocks`).
    pub(crate) sizes: Vec<usize>,
    /// `z` at the window's edge (`m`).
    pub(crate) z: DVector<f64>,
    /// The window's edge.
    pub(crate) edge: f64,
}

impl Tail {
    /// `w(t)`.
    pub(crate) fn at<W: Dim>(&self, t: f64, dim: W) -> OVector<f64, W>
    where
        DefaultAllocator: Allocator<W>,
    {
        let shift = if self.z.is_empty() {
            DVector::zeros(self.w_eq.len())
        } else {
            &self.basis * modal_exp_times(&self.block, &self.sizes, t - self.edge, &self.z)
        };
        OVector::<f64, W>::from_fn_generic(dim, U1, |i, _| self.w_eq[i] + shift[i])
    }
}

/// `e^{A s} z` for a matrix `A` in the real modal form of the split (block diagonal with the
/// given block sizes: 1 for a real eigenvalue, 2 for a complex pair, up to round-off), block by
/// block in closed form: `O(m)` instead of a dense matrix exponential per evaluation; a larger
/// block (a side whose eigenvalues cluster, see [`crate::linalg::split::CLUSTER_GAP`]) by its
/// own exponential. The
/// off-block entries are round-off (the split's `block_residual`) and are ignored.
fn modal_exp_times(a: &DMatrix<f64>, sizes: &[usize], s: f64, z: &DVector<f64>) -> DVector<f64> {
    let m = z.len();
    let mut out = DVector::zeros(m);
    let mut i = 0;
    for &size in sizes {
        if i >= m {
            break;
        }
        if size == 1 || i + 1 >= m {
            out[i] = (a[(i, i)] * s).exp() * z[i];
            i += 1;
            continue;
        }
        if size > 2 {
            // One dense block of a clustered side (`Split::blocks`): its exponential.
            let k = size.min(m - i);
            let block = a.view((i, i), (k, k)).into_owned();
            let e = crate::plants::linear::modal::expm(&block, s);
            out.rows_mut(i, k).copy_from(&(e * z.rows(i, k)));
            i += k;
            continue;
        }
        // e^{M s} for M = [[p, q], [r, w]] = mu I + N with N^2 = d I: for a complex pair
        // (d < 0) e^{M s} = e^{mu s} (cos(beta s) I + sin(beta s) / beta N), beta = sqrt(-d).
        let (p, q, r, w) = (a[(i, i)], a[(i, i + 1)], a[(i + 1, i)], a[(i + 1, i + 1)]);
        let mu = 0.5 * (p + w);
        let (n11, n22) = (p - mu, w - mu);
        let d = n11 * n11 + q * r;
        let (ec, es) = if d < 0.0 {
            let beta = (-d).sqrt();
            let e = (mu * s).exp();
            (e * (beta * s).cos(), e * (beta * s).sin() / beta)
        } else if d > 0.0 {
            // Two real eigenvalues mu +- beta (a dense block of a clustered side, where d is
            // round-off of either sign, or a pair that is not one). For a small beta |s| the
            // difference of the two exponentials would cancel: sinh(beta s) / beta directly
            // (libm's sinh keeps its relative accuracy near 0); for a large one the
            // exponentials apart, so that no inf * 0 appears.
            let beta = d.sqrt();
            let x = beta * s;
            if x.abs() < 20.0 {
                let e = (mu * s).exp();
                let sinhc = if x != 0.0 { x.sinh() / beta } else { s };
                (e * x.cosh(), e * sinhc)
            } else {
                let (ep, em) = (((mu + beta) * s).exp(), ((mu - beta) * s).exp());
                (0.5 * (ep + em), 0.5 * (ep - em) / beta)
            }
        } else {
            let e = (mu * s).exp();
            (e, e * s)
        };
        let (z0, z1) = (z[i], z[i + 1]);
        out[i] = (ec + es * n11) * z0 + es * q * z1;
        out[i + 1] = es * r * z0 + (ec + es * n22) * z1;
        i += 2;
    }
    out
}

/// The result of [`crate::inversion::invert`]: the stable inverse of a [`NormalForm`] system
/// along a [`Reference`], for every time: dense inside the window `[t_start, t_end]`, along the
/// linearised manifolds outside it (the tails), with diagnostics.
#[derive(Debug, Clone)]
pub struct StableInverse<S: NormalForm, R>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    /// The integrator the sweeps used (`Rk45` or `Dop853`, never `Auto`; the spectral method has
    /// no sweeps and reports the resolved `integrator` option here, unused).
    pub integrator: Integrator,
    /// The method used.
    pub method: Method,
    /// The desired output.
    pub reference: R,
    /// Window start.
    pub t_start: f64,
    /// Window end.
    pub t_end: f64,
    /// Where results are shown by default (CSV, closed-loop span): the window, or for a plant
    /// with exact tails (linear) the transition padded until the tails decayed to `tail_tol`.
    pub output_window: [f64; 2],
    /// What the caller should know about the result: where `max_padding` capped the
    /// automatic window, sweeps run on zero dynamics too stiff for them, the solver `auto` fell
    /// back to (notes joined by `"; "`).
    pub note: Option<String>,
    /// The size of the unstable part at the window start relative to its largest size in the
    /// window (how much of the pre-actuation the window cuts; about `tail_tol` for the
    /// automatic window).
    pub tail_start: f64,
    /// The size of the stable part at the window end relative to its largest size.
    pub tail_end: f64,
    /// Picard iterations done.
    pub iterations: usize,
    /// Why the iteration ended.
    pub termination: Termination,
    /// `||z1 - z1^0||_inf` after each iteration.
    pub changes: Vec<f64>,
    /// Right-hand-side evaluations of all sweeps (not the replay).
    pub rhs_evals: usize,
    /// Accepted steps of all sweeps.
    pub steps: usize,
    /// Maximum `|y - y_d|` of the open-loop replay over the window (`None` if not run).
    pub replay_max_error: Option<f64>,
    /// Right-hand-side evaluations of the replay.
    pub replay_rhs_evals: usize,
    /// The number of segments of the replay: each restarts from the desired state, so that an
    /// unstable plant does not amplify the integration error over the whole window (1 for a
    /// plant that is not unstable).
    pub replay_segments: usize,
    /// Grid spacing of [`StableInverse::u_max`] (the inversion's `check_dt`).
    pub(crate) check_dt: f64,
    /// `max |u_d|` on the check grid, computed on first use.
    pub(crate) u_max: std::sync::OnceLock<f64>,
    /// The split's `T` (columns: stable basis, then unstable basis).
    pub t_matrix: OMatrix<f64, S::Internal, S::Internal>,
    /// Number of stable coordinates.
    pub n_stable: usize,
    pub(crate) system: S,
    pub(crate) order: usize,
    pub(crate) w0: OVector<f64, S::Internal>,
    pub(crate) stable: Half<S::Internal>,
    pub(crate) unstable: Half<S::Internal>,
    pub(crate) before: Tail,
    pub(crate) after: Tail,
}

impl<S: NormalForm, R: Reference> StableInverse<S, R>
where
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    /// Whether the iteration converged.
    pub fn converged(&self) -> bool {
        matches!(
            self.termination,
            Termination::Converged | Termination::NoiseFloor | Termination::Linear
        )
    }

    /// The system the inverse was computed for.
    pub fn system(&self) -> &S {
        &self.system
    }

    /// The window `[t_start, t_end]`.
    pub fn window(&self) -> [f64; 2] {
        [self.t_start, self.t_end]
    }

    /// The grid spacing of the change norm and of [`u_max`](Self::u_max) (the inversion's
    /// `check_dt`).
    pub fn check_dt(&self) -> f64 {
        self.check_dt
    }

    /// `max |u_d|` on the grid of spacing [`check_dt`](Self::check_dt) over the window. Computed
    /// on the first call (about 3000 evaluations of (22) for the paper's case) and cached, so
    /// that an inversion does not pay for a diagnostic its caller may not need.
    ///
    /// # Errors
    /// [`InversionError::System`] if the system cannot be evaluated on the grid.
    pub fn u_max(&self) -> Result<f64, InversionError> {
        if let Some(&u) = self.u_max.get() {
            return Ok(u);
        }
        let grid = named_grid(self.t_start, self.t_end, self.check_dt, "check_dt")?;
        if let Some((u, _)) = self.linear_inputs(&grid)? {
            let u_max = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            return Ok(*self.u_max.get_or_init(|| u_max));
        }
        let mut hint = EvalHint::default();
        let mut u_max = 0.0f64;
        for t in grid {
            u_max = u_max.max(self.eval_hint(t, &mut hint)?.u.abs());
        }
        Ok(*self.u_max.get_or_init(|| u_max))
    }

    /// `u_d` at the sorted `times` inside the window without the states, for a solution in
    /// closed form ([`HalfDense::Exact`]) of a system whose input is affine in the internal
    /// state and the jet (a linear plant): `u = u0 + k_w . w + k_j . jet`, the coefficients read
    /// off the system at unit vectors and checked at one more point; `None` otherwise. With the
    /// inputs, the scale of their rounding: the closed form's (`Polynomial::rounding`) and the jet
    /// terms', `eps (|u0 + k_w . w0| + max_t sum_m |k_m y^(m)(t)|)`.
    fn linear_inputs(&self, times: &[f64]) -> Result<Option<(Vec<f64>, f64)>, InversionError> {
        let HalfDense::Exact(exact) = &self.stable.dense else {
            return Ok(None);
        };
        let dim = self.w0.shape_generic().0;
        let nw = self.w0.len();
        let order = self.order;
        let u_of = |w: &OVector<f64, S::Internal>, jet: &Jet| -> Result<f64, InversionError> {
            Ok(self.system.internal(w, jet).map_err(SystemError::new)?.1)
        };
        let zero_w = OVector::<f64, S::Internal>::zeros_generic(dim, U1);
        let zero_jet = Jet::constant(0.0, order);
        let u00 = u_of(&zero_w, &zero_jet)?;
        let mut k_w = DVector::zeros(nw);
        for i in 0..nw {
            let mut e = zero_w.clone();
            e[i] = 1.0;
            k_w[i] = u_of(&e, &zero_jet)? - u00;
        }
        let mut k_j = vec![0.0; order + 1];
        for (m, k) in k_j.iter_mut().enumerate() {
            let jet = Jet::from_fn(order, |v| v[m] = 1.0);
            *k = u_of(&zero_w, &jet)? - u00;
        }
        let affine = |w: &OVector<f64, S::Internal>, jet: &Jet| {
            u00 + (0..nw).map(|i| k_w[i] * w[i]).sum::<f64>()
                + k_j
                    .iter()
                    .zip(jet.as_slice())
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
        };
        // One check away from the unit vectors: a system whose input is not affine keeps
        // the general path.
        let probe_w = OVector::<f64, S::Internal>::from_fn_generic(dim, U1, |i, _| {
            0.3 + 0.7 * (i as f64 + 1.0).sqrt()
        });
        let probe_jet = Jet::from_fn(order, |v| {
            for (m, x) in v.iter_mut().enumerate() {
                *x = 1.1 - 0.4 * m as f64;
            }
        });
        let got = u_of(&probe_w, &probe_jet)?;
        let want = affine(&probe_w, &probe_jet);
        let scale = u00.abs()
            + k_w.iter().map(|v| v.abs()).sum::<f64>() * 2.0
            + k_j.iter().map(|v| v.abs()).sum::<f64>() * 2.0;
        let affine_ok = (got - want).abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE);
        if !affine_ok {
            return Ok(None);
        }
        // u = u0 + k_w . (w0 + T z) + k_j . jet: k_z = T' k_w.
        let t_dense = DMatrix::from_fn(nw, nw, |i, j| self.t_matrix[(i, j)]);
        let k_z = t_dense.transpose() * &k_w;
        let constant = u00 + (0..nw).map(|i| k_w[i] * self.w0[i]).sum::<f64>();
        let mut out = Vec::with_capacity(times.len());
        exact.dot_at(&k_z, times, &mut out);
        let mut jet_scale = 0.0f64;
        for (u, &t) in out.iter_mut().zip(times) {
            let jet = self.reference.jet(t, order);
            let (mut sum, mut size) = (0.0, 0.0);
            for (a, b) in k_j.iter().zip(jet.as_slice()) {
                sum += a * b;
                size += (a * b).abs();
            }
            jet_scale = jet_scale.max(size);
            *u += constant + sum;
        }
        let rounding = exact.rounding(&k_z) + f64::EPSILON * (constant.abs() + jet_scale);
        Ok(Some((out, rounding)))
    }

    /// Keep `u_max`, the maximum of `|u_d|` over the check grid sampled by [`points`](Self::points)
    /// or a caller (see
    /// [`DynInverse::for_each_sample`](crate::system::DynInverse::for_each_sample)); a value
    /// already kept (the same, from an earlier pass) stays.
    pub(crate) fn keep_u_max(&self, u_max: f64) {
        let _ = self.u_max.set(u_max);
    }

    /// The split coordinates `z = (z1, z2)` at `t` inside the window (clamped to the sweeps).
    #[inline]
    pub fn z_hint(&self, t: f64, hint: &mut EvalHint) -> OVector<f64, S::Internal> {
        if matches!(self.stable.dense, HalfDense::Exact(_)) {
            // One closed-form solution holds both halves.
            return self.stable.at(t, &mut hint.stable);
        }
        let mut z = self.stable.at(t, &mut hint.stable);
        let b = self.unstable.at(t, &mut hint.unstable);
        for i in self.n_stable..z.len() {
            z[i] = b[i];
        }
        z
    }

    /// The desired internal state at any `t`: the sweeps inside the window, the tails outside.
    #[inline]
    pub fn w_hint(&self, t: f64, hint: &mut EvalHint) -> OVector<f64, S::Internal> {
        if t < self.t_start {
            return self.before.at(t, self.w0.shape_generic().0);
        }
        if t > self.t_end {
            return self.after.at(t, self.w0.shape_generic().0);
        }
        &self.w0 + &self.t_matrix * self.z_hint(t, hint)
    }

    /// The desired state and nominal input at `t`, using cursors (fast for nearly monotone
    /// times).
    ///
    /// # Errors
    /// [`InversionError::System`] if the system cannot be evaluated.
    #[inline]
    pub fn eval_hint(
        &self,
        t: f64,
        hint: &mut EvalHint,
    ) -> Result<DesiredPoint<S::State, S::Internal>, InversionError> {
        let jet = self.reference.jet(t, self.order);
        let w = self.w_hint(t, hint);
        let (_, u) = self.system.internal(&w, &jet).map_err(SystemError::new)?;
        Ok(DesiredPoint {
            t,
            jet,
            x: self.system.full_state(&w, &jet),
            w,
            u,
        })
    }

    /// The desired state and nominal input at any `t` (inside the window from the sweeps,
    /// outside it from the tails).
    ///
    /// # Errors
    /// [`InversionError::InvalidTime`] for a NaN `t`; as [`eval_hint`](Self::eval_hint).
    pub fn eval(&self, t: f64) -> Result<DesiredPoint<S::State, S::Internal>, InversionError> {
        if t.is_nan() {
            return Err(InversionError::InvalidTime { t });
        }
        self.eval_hint(t, &mut EvalHint::default())
    }

    /// The desired points at the given times (any order, any time; sorted times are fastest).
    ///
    /// # Errors
    /// As [`eval`](Self::eval).
    pub fn points_at(&self, times: &[f64]) -> Result<Vec<PointOf<S>>, InversionError> {
        let mut hint = EvalHint::default();
        times
            .iter()
            .map(|&t| {
                if t.is_nan() {
                    Err(InversionError::InvalidTime { t })
                } else {
                    self.eval_hint(t, &mut hint)
                }
            })
            .collect()
    }

    /// `u_d` alone at the given times (any order, any time): the `u` of
    /// [`points_at`](Self::points_at), to rounding. For a linear plant solved in closed form,
    /// the sorted times inside the window are read off the input's affine map without building
    /// states (the reference's jet and a few multiply-adds per zero and time on a uniform
    /// grid), the ones before and after it from the tails; any other case evaluates each point
    /// (keeping only its input).
    ///
    /// # Errors
    /// As [`eval`](Self::eval).
    pub fn inputs_at(&self, times: &[f64]) -> Result<Vec<f64>, InversionError> {
        let mut hint = EvalHint::default();
        let mut input = |t: f64| {
            if t.is_nan() {
                Err(InversionError::InvalidTime { t })
            } else {
                Ok(self.eval_hint(t, &mut hint)?.u)
            }
        };
        // (A NaN compares false: such times are not sorted, and are refused below.)
        if times.windows(2).all(|w| w[0] <= w[1]) {
            let first = times.partition_point(|t| *t < self.t_start);
            let end = times.partition_point(|t| *t <= self.t_end);
            if end > first {
                let window = &times[first..end];
                // The affine map steps free responses along the grid; checked against the
                // general evaluation at nine of its times, and left for it if they disagree
                // beyond the rounding both carry (never a faster wrong number).
                let checked = self.linear_inputs(window)?.filter(|(inside, rounding)| {
                    let peak = inside.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let tol = 1e-11 * peak + MAP_ROUNDINGS * rounding;
                    (0..=8).all(|j| {
                        let k = j * (window.len() - 1) / 8;
                        self.eval(window[k])
                            .is_ok_and(|p| (p.u - inside[k]).abs() <= tol)
                    })
                });
                if let Some((inside, _)) = checked {
                    let mut out = Vec::with_capacity(times.len());
                    for &t in &times[..first] {
                        out.push(input(t)?);
                    }
                    out.extend(inside);
                    for &t in &times[end..] {
                        out.push(input(t)?);
                    }
                    return Ok(out);
                }
            }
        }
        times.iter().map(|&t| input(t)).collect()
    }

    /// The desired points on the round grid `k dt` covering the window `[t_start, t_end]`
    /// ([`round_grid`]). When that grid is [`u_max`](Self::u_max)'s (the check grid
    /// `t_start + k check_dt`, as when the window starts on a multiple of `check_dt`), its
    /// value is kept from these points instead of being computed again.
    ///
    /// # Errors
    /// As [`round_grid`], and as [`eval`](Self::eval).
    pub fn points(&self, dt: f64) -> Result<Vec<PointOf<S>>, InversionError> {
        let grid = round_grid(self.t_start, self.t_end, dt)?;
        let points = self.points_at(&grid)?;
        if dt == self.check_dt && is_uniform_grid(&grid, self.t_start, self.t_end, dt) {
            self.keep_u_max(points.iter().fold(0.0f64, |m, p| m.max(p.u.abs())));
        }
        Ok(points)
    }

    /// Sample on the round grid `k dt` covering the window ([`points`](Self::points)).
    ///
    /// # Errors
    /// As [`points`](Self::points).
    pub fn sample(&self, dt: f64) -> Result<Samples<S::State, S::Internal>, InversionError> {
        let points = self.points(dt)?;
        let n = points.len();
        let mut out = Samples {
            t: Vec::with_capacity(n),
            yd: Vec::with_capacity(n),
            w: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
        };
        for p in points {
            out.t.push(p.t);
            out.yd.push(p.jet.y());
            out.w.push(p.w);
            out.x.push(p.x);
            out.u.push(p.u);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modal_exponential_matches_the_dense_one() {
        // Blocks: a real eigenvalue, a complex pair (general 2 x 2 with N^2 < 0), a real one.
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                -0.7, 0.0, 0.0, 0.0, //
                0.0, -0.3, 2.1, 0.0, //
                0.0, -1.4, -0.5, 0.0, //
                0.0, 0.0, 0.0, 1.9,
            ],
        );
        let z = DVector::from_vec(vec![1.0, -0.4, 0.8, 0.3]);
        for s in [-3.0, -0.25, 0.0, 0.6, 2.5] {
            let want = (&a * s).exp() * &z;
            let got = modal_exp_times(&a, &[1, 2, 1], s, &z);
            assert!(
                (want - got).amax() < 1e-13 * (1.9f64 * 3.0).exp(),
                "s = {s}"
            );
        }
    }

    /// The blocks of a clustered side: a rotated Jordan block `[[1, 1], [0, 1]]` whose computed
    /// `d = n11^2 + q r` is round-off (its `r` moved so that `d` is about `+1e-30`, `-1e-30`,
    /// `0` before rounding: round-off of either sign), and a dense `3 x 3` block: against
    /// `e^{J s}` by hand (`e^s [[1, s], [0, 1]]` in the Jordan basis).
    #[test]
    fn clustered_blocks_match_their_exponentials_by_hand() {
        let v = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, -0.4, 1.0]);
        let vi = v.clone().try_inverse().unwrap();
        let j = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]);
        let z = DVector::from_vec(vec![0.7, -1.1]);
        for tweak in [1e-30, -1e-30, 0.0] {
            let mut a = &v * &j * &vi;
            // Move r so that d = n11^2 + q r is `tweak` up to its rounding.
            let n11 = 0.5 * (a[(0, 0)] - a[(1, 1)]);
            a[(1, 0)] = (tweak - n11 * n11) / a[(0, 1)];
            for s in [-6.0, -0.5, 0.3, 4.0] {
                let want = &v
                    * DMatrix::from_row_slice(2, 2, &[1.0, s, 0.0, 1.0])
                    * &vi
                    * &z
                    * f64::exp(s);
                let got = modal_exp_times(&a, &[2], s, &z);
                let err = (&want - &got).amax() / want.amax();
                assert!(err < 1e-12, "d = {tweak}, s = {s}: {err}");
            }
        }
        // A dense 3 x 3 block beside a 1 x 1 one: the block's own exponential.
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                -2.0, 1.0, 0.5, 0.0, //
                0.0, -2.0, 1.0, 0.0, //
                0.0, 0.0, -2.0, 0.0, //
                0.0, 0.0, 0.0, -0.5,
            ],
        );
        let z = DVector::from_vec(vec![1.0, 2.0, -1.0, 3.0]);
        for s in [0.0, 0.7, 3.0] {
            // e^{(-2 I + N) s} = e^{-2 s} (I + N s + N^2 s^2 / 2), N nilpotent.
            let n = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
            let e3 =
                (DMatrix::identity(3, 3) + &n * s + &n * &n * (s * s / 2.0)) * f64::exp(-2.0 * s);
            let want_top = e3 * z.rows(0, 3);
            let got = modal_exp_times(&a, &[3, 1], s, &z);
            assert!((got.rows(0, 3) - want_top).amax() < 1e-13, "s = {s}");
            assert!((got[3] - 3.0 * f64::exp(-0.5 * s)).abs() < 1e-15);
        }
    }
}
