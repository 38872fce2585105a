//! The generic controllers: tracking with a feedforward (the law (25) with the stable inverse),
//! feedback alone, and classical (causal) inversion.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, OVector, U0, U1};

use super::{Feedback, Feedforward};
use crate::reference::{integration_breakpoints, Reference};
use crate::system::{NormalForm, SystemError};

/// The controller state of a memoryless law: a vector of dimension 0. (A free function: in the
/// generic impls, the allocator bounds in scope hide nalgebra's constructors for `U0`.)
#[inline(always)]
fn empty() -> OVector<f64, U0> {
    OVector::<f64, U0>::zeros()
}

/// Feedforward plus feedback: `u = u_d + fb(x_d, x)`, with `(x_d, u_d)` from a [`Feedforward`]
/// (a stable inverse). With the robot's [`PdGains`](crate::plants::robot::PdGains) this is the
/// paper's law (25); with a [`StateFeedback`](super::StateFeedback) `u = u_d + K (x_d - x)`.
#[derive(Debug, Clone)]
pub struct Tracking<F, B, X: Dim>
where
    F: Feedforward<X>,
    DefaultAllocator: Allocator<X>,
{
    feedforward: F,
    feedback: B,
    name: String,
    hint: F::Hint,
    /// The time-only part of the law at the last time evaluated: `(t, x_d, u_d)`.
    /// Finite-difference Jacobians evaluate the law at one `t` for many states.
    last: Option<(f64, OVector<f64, X>, f64)>,
}

impl<F, B, X: Dim> Tracking<F, B, X>
where
    F: Feedforward<X>,
    B: Feedback<X>,
    DefaultAllocator: Allocator<X>,
{
    /// `u = u_d + fb(x_d, x)`, named `stable-inversion`.
    pub fn new(feedforward: F, feedback: B) -> Self {
        Self {
            feedforward,
            feedback,
            name: "stable-inversion".to_string(),
            hint: F::Hint::default(),
            last: None,
        }
    }

    /// The same law with another name.
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// The feedforward.
    pub fn feedforward(&self) -> &F {
        &self.feedforward
    }

    /// The feedback law.
    pub fn feedback(&self) -> &B {
        &self.feedback
    }
}

impl<F, B, X: Dim> super::Controller<X> for Tracking<F, B, X>
where
    F: Feedforward<X>,
    B: Feedback<X>,
    DefaultAllocator: Allocator<X>,
{
    type State = U0;

    fn name(&self) -> String {
        self.name.clone()
    }

    fn state_dim(&self) -> U0 {
        Const::<0>
    }

    /// `c` is not used and `dc = 0`.
    fn is_static(&self) -> bool {
        true
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &OVector<f64, X>,
        _c: &OVector<f64, U0>,
    ) -> (f64, OVector<f64, U0>) {
        let zero = empty();
        let fresh = !matches!(&self.last, Some((tl, _, _)) if *tl == t);
        if fresh {
            match self.feedforward.desired(t, &mut self.hint) {
                Some((xd, ud)) => self.last = Some((t, xd, ud)),
                None => return (f64::NAN, zero),
            }
        }
        let Some((_, xd, ud)) = &self.last else {
            return (f64::NAN, zero);
        };
        (*ud + self.feedback.feedback(xd, x), zero)
    }

    fn initial_state(&self, _t0: f64) -> OVector<f64, U0> {
        empty()
    }

    fn reference(&self, t: f64) -> f64 {
        self.feedforward.output(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.feedforward.breakpoints()
    }
}

/// Feedback alone, on the quasi-static reference state: `u = fb(x_ref(t), x)` with
/// `x_ref(t) = x(w_ref, y_d(t), .., y_d^(r-1))`, where `w_ref` interpolates the equilibria of
/// the two rest outputs linearly in `y_d` (exact for a linear plant and for plants whose
/// equilibrium does not move, like the robot and the cart-pole). For the robot with its PD
/// gains this is the paper's PD comparison: `a_p (y_d - (theta_r - theta_p)) + a_d (..)'`.
#[derive(Debug, Clone)]
pub struct FeedbackOnly<S: NormalForm, R, B>
where
    DefaultAllocator: Allocator<S::Internal>,
{
    system: S,
    reference: R,
    feedback: B,
    order: usize,
    rest: (f64, f64),
    w_rest: (OVector<f64, S::Internal>, OVector<f64, S::Internal>),
}

impl<S, R, B> FeedbackOnly<S, R, B>
where
    S: NormalForm,
    R: Reference,
    B: Feedback<S::State>,
    DefaultAllocator: Allocator<S::State> + Allocator<S::Internal>,
{
    /// Feedback `feedback` on the quasi-static reference of `reference` for `system`.
    ///
    /// # Errors
    /// [`SystemError`] when the equilibria of the rest outputs cannot be found.
    pub fn new(system: S, reference: R, feedback: B) -> Result<Self, SystemError> {
        let rest = reference.rest();
        let w0 = system.equilibrium(rest.0).map_err(SystemError::new)?;
        let w1 = system.equilibrium(rest.1).map_err(SystemError::new)?;
        Ok(Self {
            order: system.relative_degree(),
            system,
            reference,
            feedback,
            rest,
            w_rest: (w0, w1),
        })
    }

    /// The quasi-static reference state at `t`.
    pub fn reference_state(&self, t: f64) -> OVector<f64, S::State> {
        let jet = self.reference.jet(t, self.order);
        let (c0, c1) = self.rest;
        let s = if c1 != c0 {
            (jet.y() - c0) / (c1 - c0)
        } else {
            0.0
        };
        let w = &self.w_rest.0 + (&self.w_rest.1 - &self.w_rest.0) * s;
        self.system.full_state(&w, &jet)
    }
}

impl<S, R, B> super::Controller<S::State> for FeedbackOnly<S, R, B>
where
    S: NormalForm,
    R: Reference,
    B: Feedback<S::State>,
    DefaultAllocator: Allocator<S::State> + Allocator<S::Internal>,
{
    type State = U0;

    fn name(&self) -> String {
        "pd".to_string()
    }

    fn state_dim(&self) -> U0 {
        Const::<0>
    }

    /// `c` is not used and `dc = 0`.
    fn is_static(&self) -> bool {
        true
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &OVector<f64, S::State>,
        _c: &OVector<f64, U0>,
    ) -> (f64, OVector<f64, U0>) {
        let xr = self.reference_state(t);
        (self.feedback.feedback(&xr, x), empty())
    }

    fn initial_state(&self, _t0: f64) -> OVector<f64, U0> {
        empty()
    }

    fn reference(&self, t: f64) -> f64 {
        self.reference.y(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        integration_breakpoints(&self.reference, self.order)
    }
}

/// Classical (causal) inversion: the reference dynamics (16) integrated forward in time from
/// the equilibrium of `y_d(t0)` at the start time `t0` (controller state `c = w`), its input fed
/// forward together with feedback on its desired state. For a non-minimum-phase system `w`
/// grows without bound.
#[derive(Debug, Clone)]
pub struct CausalInversion<S: NormalForm, R, B> {
    model: S,
    reference: R,
    feedback: B,
    order: usize,
}

impl<S: NormalForm, R: Reference, B> CausalInversion<S, R, B> {
    /// Causal inversion of `model` along `reference`, with `feedback`.
    pub fn new(model: S, reference: R, feedback: B) -> Self {
        Self {
            order: model.relative_degree(),
            model,
            reference,
            feedback,
        }
    }
}

impl<S, R, B> super::Controller<S::State> for CausalInversion<S, R, B>
where
    S: NormalForm,
    R: Reference,
    B: Feedback<S::State>,
    DefaultAllocator: Allocator<S::State> + Allocator<S::Internal>,
{
    type State = S::Internal;

    fn name(&self) -> String {
        "causal-inversion".to_string()
    }

    fn state_dim(&self) -> S::Internal {
        self.model.internal_dim()
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &OVector<f64, S::State>,
        c: &OVector<f64, S::Internal>,
    ) -> (f64, OVector<f64, S::Internal>) {
        let jet = self.reference.jet(t, self.order);
        match self.model.internal(c, &jet) {
            Ok((dw, u)) => {
                let xd = self.model.full_state(c, &jet);
                (u + self.feedback.feedback(&xd, x), dw)
            }
            Err(_) => (
                f64::NAN,
                OVector::<f64, S::Internal>::zeros_generic(c.shape_generic().0, U1),
            ),
        }
    }

    /// The equilibrium of the output at `t0`: `w*(y_d(t0))` (zero if there is none).
    fn initial_state(&self, t0: f64) -> OVector<f64, S::Internal> {
        let c = self.reference.y(t0);
        self.model.equilibrium(c).unwrap_or_else(|_| {
            OVector::<f64, S::Internal>::zeros_generic(self.model.internal_dim(), U1)
        })
    }

    fn reference(&self, t: f64) -> f64 {
        self.reference.y(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        integration_breakpoints(&self.reference, self.order)
    }
}
