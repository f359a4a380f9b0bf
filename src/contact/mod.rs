//! Contact by Incremental Potential Contact (IPC): barriers on primitive
//! distances, continuous collision detection in the line search, a broad
//! phase, and a collision set that changes during Newton's method.
//!
//! | piece | module |
//! |---|---|
//! | the surface primitives (tet boundaries, cloth triangles) | [`surface`] |
//! | closest-feature classification and the squared-distance kernel | [`closest_point`] (in `energy/`, re-exported) |
//! | the log barrier on squared distances, the edge–edge mollifier, subspace PSD projection | [`barrier`] (in `energy/`, re-exported) |
//! | automatic barrier stiffness κ (IPC §4.3) | [`stiffness`] |
//! | spatial-hash broad phase | [`broad_phase`] |
//! | candidate and active pairs, the CCD step bound | [`collisions`] |
//! | additive CCD: conservative time-of-impact lower bounds | [`ccd`] |
//! | the barrier potential over a surface | [`ipc`] |
//! | base Hessian + contact blocks, pattern rebuilt only when couplings change | [`hessian`] |
//! | implicit Euler with contact | [`integrator`] |
//! | independent triangle–triangle intersection checks | [`intersection`] |
//!
//! The distance and barrier stencils are built-in energies:
//! [`PointTriangleDistance`](crate::energies::PointTriangleDistance),
//! [`EdgeEdgeDistance`](crate::energies::EdgeEdgeDistance),
//! [`PointTriangleBarrier`](crate::energies::PointTriangleBarrier),
//! [`EdgeEdgeBarrier`](crate::energies::EdgeEdgeBarrier).
//!
//! Reference: Li, Ferguson, Schneider, Langlois, Zorin, Panozzo, Jiang,
//! Kaufman, "Incremental Potential Contact", SIGGRAPH 2020; Li, Kaufman,
//! Jiang, "Codimensional Incremental Potential Contact", SIGGRAPH 2021
//! (additive CCD).

pub mod broad_phase;
pub mod ccd;
pub mod collisions;
pub mod hessian;
pub mod integrator;
pub mod intersection;
pub mod ipc;
pub mod stiffness;
pub mod surface;

pub use crate::energy::{barrier, closest_point};
pub use integrator::{ContactEuler, ContactPotential, ContactStepInfo};
pub use ipc::IpcContact;
pub use surface::ContactSurface;
