//! Stage 7, integrate in time: the `Integrator` trait and the implicit, linearized, quasi-static,
//! explicit and XPBD steppers, and Vertex Block Descent.

pub mod explicit;
pub mod implicit_euler;
pub mod integrator;
pub mod linearized_implicit_euler;
pub mod potential;
pub mod quasi_static;
pub mod vbd;
pub mod xpbd;
