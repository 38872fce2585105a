//! Mechanical plants given as text, chosen at run time: the number of coordinates picks a
//! fixed-size instance (2 to 6 coordinates: states on the stack, no allocation per evaluation)
//! or the dynamically sized one.

use nalgebra::{Dyn, U2, U3, U4, U5, U6};

use crate::inversion::{invert, InversionError, InversionOptions, Observer, StableInverse};
use crate::plants::expression::{ExpressionError, ExpressionPlant, MechanicalSpec};
use crate::reference::Trajectory;

/// A mechanical plant given as text, by its number of coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyMechanical {
    /// Two coordinates.
    N2(ExpressionPlant<U2>),
    /// Three coordinates.
    N3(ExpressionPlant<U3>),
    /// Four coordinates.
    N4(ExpressionPlant<U4>),
    /// Five coordinates.
    N5(ExpressionPlant<U5>),
    /// Six coordinates.
    N6(ExpressionPlant<U6>),
    /// Any other number.
    Dyn(ExpressionPlant<Dyn>),
}

/// The stable inverse of an [`AnyMechanical`] (its fixed-size variants hold their samples in
/// place, so the variants differ in size; an inverse is made once per inversion).
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyMechanicalInverse {
    /// Two coordinates.
    N2(StableInverse<ExpressionPlant<U2>, Trajectory>),
    /// Three coordinates.
    N3(StableInverse<ExpressionPlant<U3>, Trajectory>),
    /// Four coordinates.
    N4(StableInverse<ExpressionPlant<U4>, Trajectory>),
    /// Five coordinates.
    N5(StableInverse<ExpressionPlant<U5>, Trajectory>),
    /// Six coordinates.
    N6(StableInverse<ExpressionPlant<U6>, Trajectory>),
    /// Any other number.
    Dyn(StableInverse<ExpressionPlant<Dyn>, Trajectory>),
}

/// Call `$body` with `$s` bound to the concrete plant inside an [`AnyMechanical`] (or, with
/// the same arms, the inverse inside an [`AnyMechanicalInverse`]: give its path as `$enum`).
#[macro_export]
macro_rules! with_mechanical {
    ($enum:path, $value:expr, $s:ident => $body:expr) => {{
        use $enum as E;
        match $value {
            E::N2($s) => $body,
            E::N3($s) => $body,
            E::N4($s) => $body,
            E::N5($s) => $body,
            E::N6($s) => $body,
            E::Dyn($s) => $body,
        }
    }};
}

impl AnyMechanical {
    /// The plant of `spec`, fixed-size where the number of coordinates allows.
    ///
    /// # Errors
    /// As [`MechanicalSpec::plant`].
    pub fn new(spec: &MechanicalSpec) -> Result<Self, ExpressionError> {
        Ok(match spec.dof() {
            2 => Self::N2(spec.plant_sized()?),
            3 => Self::N3(spec.plant_sized()?),
            4 => Self::N4(spec.plant_sized()?),
            5 => Self::N5(spec.plant_sized()?),
            6 => Self::N6(spec.plant_sized()?),
            _ => Self::Dyn(spec.plant()?),
        })
    }

    /// The stable inverse of `reference`.
    ///
    /// # Errors
    /// As [`invert`].
    pub fn invert(
        &self,
        reference: &Trajectory,
        opts: &InversionOptions,
        observer: &mut dyn Observer,
    ) -> Result<AnyMechanicalInverse, InversionError> {
        use AnyMechanicalInverse as I;
        Ok(match self {
            Self::N2(s) => I::N2(invert(s, reference, opts, observer)?),
            Self::N3(s) => I::N3(invert(s, reference, opts, observer)?),
            Self::N4(s) => I::N4(invert(s, reference, opts, observer)?),
            Self::N5(s) => I::N5(invert(s, reference, opts, observer)?),
            Self::N6(s) => I::N6(invert(s, reference, opts, observer)?),
            Self::Dyn(s) => I::Dyn(invert(s, reference, opts, observer)?),
        })
    }
}
