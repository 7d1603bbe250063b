//! The engine's own excitation: the crank train's unbalanced inertia forces and couples
//! order by order ([`crank`]), the firing order and mean torque ([`firing`]), and the
//! validated `[excitation]` of a problem ([`setup`] into [`harmonic::Excitation`]): the
//! harmonic loads at the CG per order or fixed frequency, as functions of engine speed.
//! The forced response to them is [`crate::response`].
//!
//! Conventions: engine axes `(e_a, e_b, e_c)` along the crank, across, and along the
//! reference cylinder axis ([`crank::engine_axes`] from the `[axes]` crank and a cylinder
//! direction); orders per crank revolution; phasors `Re(X̂ e^{inωt})` with `θ = ωt`
//! and cylinder 1's pin along `e_c` at `t = 0`. Units SI.

pub mod crank;
pub mod firing;
pub mod harmonic;
pub mod setup;

pub use crank::{CrankTrain, Cylinder, CylinderLayout, OrderLoad};
pub use harmonic::{Component, Excitation, Frequency, SpeedLaw, Term};
