//! What a closed loop is made of: controllers, feedback laws and feedforwards.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};

use crate::inversion::{EvalHint, StableInverse};
use crate::reference::{integration_breakpoints, Reference};
use crate::system::NormalForm;

/// A control law for a plant of state dimension `X`: `u` from the time, the plant state and
/// the controller's own state `c` (of dimension [`State`](Controller::State); `U0` for a
/// memoryless law).
pub trait Controller<X: Dim>
where
    DefaultAllocator: Allocator<X>,
{
    /// The controller state's dimension.
    type State: Dim;

    /// The controller's name (`stable-inversion`, `pd`, ...).
    fn name(&self) -> String;

    /// The controller state's dimension value.
    fn state_dim(&self) -> Self::State;

    /// The input `u` and the derivative of the controller state at `(t, x, c)`. A non-finite
    /// `u` ends the simulation with an error.
    fn evaluate(
        &mut self,
        t: f64,
        x: &OVector<f64, X>,
        c: &OVector<f64, Self::State>,
    ) -> (f64, OVector<f64, Self::State>)
    where
        DefaultAllocator: Allocator<Self::State>;

    /// `true` if [`evaluate`](Controller::evaluate) ignores `c` and returns a zero state
    /// derivative: the closed loop's Jacobian then has a zero controller block, which RODAS4
    /// exploits (fewer finite differences). A wrong `true` gives a wrong Jacobian, so the default
    /// is `false`.
    fn is_static(&self) -> bool {
        false
    }

    /// The controller state at the start time.
    fn initial_state(&self, t0: f64) -> OVector<f64, Self::State>
    where
        DefaultAllocator: Allocator<Self::State>;

    /// The desired output `y_d(t)` the controller tracks.
    fn reference(&self, t: f64) -> f64;

    /// Times where the reference is not smooth (the integration restarts there).
    fn breakpoints(&self) -> Vec<f64>;
}

/// A feedback law on the error between a desired state and the plant state.
pub trait Feedback<X: Dim>
where
    DefaultAllocator: Allocator<X>,
{
    /// The feedback input for the desired state `x_d` and the plant state `x`.
    fn feedback(&self, x_d: &OVector<f64, X>, x: &OVector<f64, X>) -> f64;

    /// The gain row `k` of the law's linearisation, `u = k . (x_d - x)` (for the closed loop's
    /// linearisation).
    fn gains(&self) -> OVector<f64, X>;
}

/// State feedback `u = K (x_d - x)` with a gain row `K`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateFeedback<X: Dim>
where
    DefaultAllocator: Allocator<X>,
{
    /// The gains `K`, one per state.
    pub k: OVector<f64, X>,
}

impl<X: Dim> StateFeedback<X>
where
    DefaultAllocator: Allocator<X>,
{
    /// `u = K (x_d - x)`.
    pub fn new(k: OVector<f64, X>) -> Self {
        Self { k }
    }

    /// No feedback (`K = 0`): the feedforward alone.
    pub fn none(dim: X) -> Self {
        Self {
            k: OVector::<f64, X>::zeros_generic(dim, nalgebra::U1),
        }
    }
}

impl<X: Dim> Feedback<X> for StateFeedback<X>
where
    DefaultAllocator: Allocator<X>,
{
    #[inline]
    fn feedback(&self, x_d: &OVector<f64, X>, x: &OVector<f64, X>) -> f64 {
        let mut u = 0.0;
        for i in 0..x.len() {
            let k = self.k[i];
            if k != 0.0 {
                u += k * (x_d[i] - x[i]);
            }
        }
        u
    }

    fn gains(&self) -> OVector<f64, X> {
        self.k.clone()
    }
}

/// A feedforward: the desired state `x_d(t)` and input `u_d(t)` along a desired output, for
/// every `t` (a stable inverse and its tails).
pub trait Feedforward<X: Dim>
where
    DefaultAllocator: Allocator<X>,
{
    /// Cursor state for fast, nearly monotone evaluation.
    type Hint: Default + Clone;

    /// `(x_d(t), u_d(t))`, or `None` where the system cannot be evaluated.
    fn desired(&self, t: f64, hint: &mut Self::Hint) -> Option<(OVector<f64, X>, f64)>;

    /// `y_d(t)`.
    fn output(&self, t: f64) -> f64;

    /// Times where the desired output is not smooth.
    fn breakpoints(&self) -> Vec<f64>;
}

/// A borrowed feedforward (an inverse kept by its caller, e.g. shared by many closed loops).
impl<X: Dim, F: Feedforward<X>> Feedforward<X> for &F
where
    DefaultAllocator: Allocator<X>,
{
    type Hint = F::Hint;

    #[inline]
    fn desired(&self, t: f64, hint: &mut Self::Hint) -> Option<(OVector<f64, X>, f64)> {
        (**self).desired(t, hint)
    }

    fn output(&self, t: f64) -> f64 {
        (**self).output(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        (**self).breakpoints()
    }
}

impl<S: NormalForm, R: Reference> Feedforward<S::State> for StableInverse<S, R>
where
    DefaultAllocator: Allocator<S::State>
        + Allocator<S::State, S::State>
        + Allocator<S::Internal>
        + Allocator<S::Internal, S::Internal>,
{
    type Hint = EvalHint;

    #[inline]
    fn desired(&self, t: f64, hint: &mut EvalHint) -> Option<(OVector<f64, S::State>, f64)> {
        self.eval_hint(t, hint).ok().map(|p| (p.x, p.u))
    }

    fn output(&self, t: f64) -> f64 {
        self.reference.y(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        integration_breakpoints(&self.reference, self.system.relative_degree())
    }
}
