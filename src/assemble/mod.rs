//! Stage 5, assemble: the system being simulated, its terms and the sparse, parallel assembly of
//! energy, gradient and Hessian (pattern built once, values refilled).

pub mod assembly;
pub mod per_element;
pub mod system;
pub mod term;
mod tets;
