//! The material point method: explicit MLS-MPM with APIC transfers, driven
//! by the same ψ(F) as the FEM path.
//!
//! A particle carries position, velocity, the affine matrix C, the
//! deformation gradient F, mass, rest volume, a plastic state and a
//! material index; the only thing MPM asks of a material is P(F) =
//! ∂ψ/∂F ([`EnergyDensityExt::first_piola`](crate::density::EnergyDensityExt::first_piola)),
//! turned into the Kirchhoff stress τ = P Fᵀ. So every energy density —
//! built-in, hand-coded, or ψ-only through AD — drives MPM with no extra
//! code, and several share one grid.
//!
//! | file | concept |
//! |---|---|
//! | [`particles`] | the material point ([`Particle`]) |
//! | [`grid`] | the background grid, stored block by block ([`Grid`]) |
//! | [`transfer`] | quadratic B-spline weights, the P2G and G2P kernels |
//! | [`material`] | ψ + plasticity behind one object-safe trait ([`Material`], [`ParticleMaterial`]) |
//! | [`plasticity`] | the plasticity hook ([`Plasticity`]), [`Liquid`], [`Snow`] |
//! | [`boundary`] | domain [`Walls`] and kinematic [`Collider`]s |
//! | [`timestep`] | the CFL bound ([`Cfl`]) and the [`StepReport`] |
//! | [`seeding`] | particles from a box or a [`TetMesh`](crate::mesh::TetMesh) |
//! | [`output`] | VTK point clouds and PNG splats |
//! | [`stepper`] | the [`Mpm`] stepper |
//!
//! 3D only.

pub mod boundary;
pub mod grid;
pub mod material;
pub mod output;
pub mod particles;
pub mod plasticity;
pub mod seeding;
pub mod stepper;
pub mod timestep;
pub mod transfer;

pub use boundary::{Collider, Condition, Motion, Path, Shape, Walls};
pub use grid::Grid;
pub use material::{Material, ParticleMaterial};
pub use output::ParticleFields;
pub use particles::Particle;
pub use plasticity::{Elastic, Liquid, Plasticity, Snow};
pub use stepper::Mpm;
pub use timestep::{Cfl, StepReport};
