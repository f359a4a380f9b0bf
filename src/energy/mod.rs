//! Stage 3, turn deformation into an energy: the traits a user implements (ψ(F), ψ̂(I₁, I₂, J), a
//! discrete energy over a few vertices, a constraint), the scalar bound, the math they use and the
//! Lamé parameters.

pub mod anisotropic;
pub mod barrier;
pub mod closest_point;
pub mod constraint;
pub mod density;
pub mod evaluation;
pub mod isotropic;
pub mod lame;
pub mod math;
pub mod scalar;
pub mod stencil;
pub mod stretch;
