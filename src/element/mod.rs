//! Stage 2, measure deformation: simplex elements that turn vertex positions into F = Ds Dm⁻¹ and
//! map an energy density to vertex forces and Hessians.

pub(crate) mod simplex;
pub mod tet4;
pub mod tri3;
