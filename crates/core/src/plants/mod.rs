//! The plants: classes of systems users bring, and the instances this crate ships.
//!
//! * [`mechanical`]: `M(q) q'' + f(q, q') = B(q) u`, `y = c . q` ([`Mechanical`], normal form
//!   [`MechanicalPlant`]), with the instances
//!   * [`robot`]: the paper's flexible-joint robot on a wobbly platform ([`Robot`]);
//!   * [`cartpole`]: the cart-pole ([`CartPole`]);
//!   * [`expression`]: any mechanical plant given as text (TOML, Python strings, sympy), compiled
//!     to tapes ([`ExpressionPlant`]);
//! * [`mimo_mechanical`]: mechanical plants with several inputs and outputs, `B(q)` of `m`
//!   columns and `y = C q` of `m` rows ([`MimoMechanicalSpec`], normal form
//!   [`MimoMechanicalPlant`]);
//! * [`LinearNmp`]: a linear non-minimum-phase test system written directly in normal form
//!   (the example of implementing [`NormalForm`](crate::system::NormalForm) by hand).

pub mod cartpole;
pub mod expression;
pub mod linear;
mod linear_nmp;
pub mod mechanical;
pub mod mimo_mechanical;
pub mod robot;

pub use cartpole::CartPole;
pub use expression::{ExpressionPlant, MechanicalSpec};
pub use linear_nmp::LinearNmp;
pub use mechanical::{
    DofM1, MechInternal, MechState, Mechanical, MechanicalError, MechanicalPlant,
};
pub use mimo_mechanical::{MimoMechanicalPlant, MimoMechanicalSpec};
pub use robot::{Robot, RobotPlant};
