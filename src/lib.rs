//! ergon: write an energy **once**; get forces, Hessians, implicit and
//! explicit time integration, XPBD and derivative checks for free.
//!
//! ```
//! use ergon::prelude::*;
//! use ergon::{implicit_euler::ImplicitEuler, integrator::Integrator, mesh::tet_box, System};
//!
//! /// A custom material: ψ = μ/2 (I₁ − D) − μ ln J + λ/2 ln² J, written once.
//! #[derive(Clone)]
//! struct Jelly { mu: f64, lambda: f64 }
//! impl EnergyDensity for Jelly {
//!     fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
//!         let j = det(f);
//!         if j <= 0.0 { return T::from(f64::INFINITY); } // inverted: +∞, never NaN
//!         let ln_j = j.ln();
//!         (first_invariant(f) - D as f64) * (0.5 * self.mu) - ln_j * self.mu
//!             + ln_j * ln_j * (0.5 * self.lambda)
//!     }
//! }
//!
//! let material = Jelly { mu: 1e4, lambda: 4e4 };
//! assert!(ergon::check::density(&material, &Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.0)).passed());
//! let mut sys = System::new();
//! let beam = sys.add_tet_mesh("beam", &tet_box([4, 1, 1], Vector3::new(0.4, 0.1, 0.1)), material, 1000.0)?;
//! for v in beam { if sys.position(v).x == 0.0 { sys.fix_vertex(v)?; } } // clamp one end
//! sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
//! let mut euler = ImplicitEuler::default();                // Newton on the incremental potential
//! for _ in 0..10 { assert!(euler.step(&mut sys, 1.0 / 60.0)?.converged); }
//! # Ok::<(), ergon::Error>(())
//! ```
//!
//! # The pipeline, module by module
//!
//! | stage | what | folder (modules) |
//! |---|---|---|
//! | discretize the real world | vertices, tets, triangles; generators and file I/O (Gmsh, TetGen, OBJ, VTU) | [`mesh`] |
//! | measure deformation | F = Ds Dm⁻¹ ([`Tet4`], [`Tri3`]); edge lengths, areas, dihedral angles in the stencils | [`element`], [`math`] |
//! | turn it into an energy | ψ(F) ([`EnergyDensity`]), an isotropic ψ̂(I₁, I₂, J) ([`IsotropicDensity`]) or a discrete energy over a few vertices ([`Stencil`]); the built-ins | [`energy`] ([`density`], [`isotropic`], [`stencil`], [`constraint`]), [`energies`] |
//! | forces and Hessians | dual-number AD by default (over F, or over three invariants and a closed-form chain rule), hand-coded kernels for built-ins, verified by [`check`] | [`ad`], [`check`] |
//! | assemble | the system, its terms; sparse, parallel, pattern built once | [`assemble`] ([`system`], [`term`], [`assembly`]) |
//! | linear algebra | PSD projection, sparse Cholesky and PCG | [`linalg`] ([`projection`], [`linear_solver`]) |
//! | minimize | Newton + line search on an objective, plain reports | [`solve`] ([`newton`], [`line_search`], [`report`]) |
//! | integrate in time | variational implicit Euler, quasi-statics, linearized implicit Euler, explicit Euler/symplectic/midpoint/RK2/RK4, XPBD; Vertex Block Descent on the implicit potential | [`integrate`] ([`implicit_euler`], [`quasi_static`], [`linearized_implicit_euler`], [`explicit`], [`xpbd`], [`vbd`]) |
//! | or: material points | explicit MLS-MPM driven by the same ψ(F) | [`mpm`] |
//! | contact | IPC barriers on point–triangle and edge–edge distances, CCD, broad phase | [`contact`] |
//! | look at it | ParaView/Blender frames, PNG snapshots (feature `render`, on by default) | [`mesh`], `render` |
//!
//! The flat paths of earlier versions (`ergon::density`, `ergon::newton`, …) are re-exports of
//! the modules in these folders.
//!
//! # Layers: which folder may use which
//!
//! A folder's code may name (`use crate::…` or a `crate::…` path) only itself, the folders
//! in its row, [`error`] (every module returns [`enum@Error`]) and the element-free math
//! [`math`] and [`scalar`]. Folders in one row are one layer and may use each other: the
//! energy traits' default derivatives are AD, and AD is generic over the traits. An entry
//! `energy::constraint` allows that one module of a folder. `crate::prelude` counts as the
//! modules it re-exports. Unit-test modules (`#[cfg(test)] mod tests`) are exempt;
//! lib.rs (the re-exports) and error.rs (which wraps [`mesh::ParseError`]) are outside the
//! table. `tests/suite/layers.rs` reads this table, fails when a file crosses it or the
//! folder graph gets a cycle, and prints the graph: `cargo test --test suite layers --
//! --nocapture`.
//!
//! | folder | may use |
//! |---|---|
//! | `linalg` | – |
//! | `mesh` | – |
//! | `ad`, `energy` | `linalg` |
//! | `energies` | `prelude` only: a built-in is written exactly like a user's material |
//! | `element` | `ad`, `energy`, `linalg` |
//! | `assemble` | `ad`, `element`, `energy`, `linalg`, `mesh` |
//! | `solve` | `linalg` |
//! | `integrate` | `assemble`, `energy::constraint`, `energy::stencil`, `linalg`, `solve` |
//! | `check` | `ad`, `element`, `energy`, `linalg` |
//! | `render` | `mesh` |
//! | `contact` | `ad`, `assemble`, `element`, `energies`, `energy`, `integrate`, `linalg`, `mesh`, `solve` |
//! | `mpm` | `ad`, `element`, `energy`, `energies` (the FEM ground as a collider), `integrate`, `linalg`, `mesh`, `render` (particle splats), `solve` |
//!
//! So energies and the energy traits see nothing of meshes, assembly, solvers or time
//! integration; integrators see no material (no `energies`, no `element`, no density);
//! mesh I/O and linear algebra see nothing above them. The `contact` and `mpm` rows are
//! written ahead of those stages; any other new folder needs a row here, or the check fails.
//!
//! Energies know nothing of solvers, integrators know nothing of materials,
//! and only the assembly knows the mesh. Every fallible function returns
//! [`Result`] with the typed [`enum@Error`]; solver reports are plain structs.
//!
//! # Where the formulas come from
//!
//! ergon grew from the lecture *Physics Based Animation*, a slide presentation that walks the
//! pipeline above (discretize the real world, initialize, pre step, measure deformation /
//! change, penalize, time integration, post step) through distance, area and bending
//! constraints, Lamé parameters from Young's modulus and Poisson's ratio, the linear, StVK,
//! corotated and Neo-Hookean densities, explicit (forward Euler, midpoint, Runge–Kutta) vs
//! implicit Euler, and (X)PBD. "The lecture's form" of an energy, in these docs, is the formula as
//! written on those slides. Each energy's docs also cite the paper or book the formula comes
//! from.
#![warn(missing_docs)]

pub mod ad;
pub mod assemble;
pub mod check;
pub mod contact;
pub mod element;
#[path = "../energies/mod.rs"]
pub mod energies;
pub mod energy;
pub mod error;
pub mod integrate;
pub mod linalg;
pub mod mesh;
pub mod mpm;
#[cfg(feature = "render")]
pub mod render;
pub mod solve;

// The flat module paths of earlier releases (`ergon::density`, `ergon::newton`, …) stay
// valid: each names the module in its pipeline folder.
pub use assemble::{assembly, per_element, system, term};
pub(crate) use element::simplex;
pub use element::{tet4, tri3};
pub use energy::{
    anisotropic, constraint, density, evaluation, isotropic, lame, math, scalar, stencil, stretch,
};
pub use integrate::{
    explicit, implicit_euler, integrator, linearized_implicit_euler, quasi_static, vbd, xpbd,
};
pub use linalg::{linear_solver, projection};
pub use solve::{line_search, newton, report};

pub use anisotropic::{AnisotropicDensity, FiberInvariants, Fibers};
pub use density::{EnergyDensity, EnergyDensityExt};
pub use error::{Error, Result};
pub use evaluation::{DensityEvaluation, Evaluation, Need, StencilEvaluation, VertexEvaluation};
pub use isotropic::{Invariants, IsotropicDensity};
pub use lame::Lame;
pub use per_element::TetInfo;
pub use projection::Projection;
pub use scalar::Real;
pub use stencil::{Stencil, StencilExt};
pub use stretch::{StretchDensity, Stretches};
pub use system::System;
pub use term::{Elements, Term};
pub use tet4::Tet4;
pub use tri3::Tri3;

/// Everything needed to write an energy: `use ergon::prelude::*;`.
pub mod prelude {
    pub use crate::ad;
    pub use crate::anisotropic::{AnisotropicDensity, FiberInvariants, Fibers};
    pub use crate::constraint::{Constraint, ConstraintKind};
    pub use crate::density::{EnergyDensity, EnergyDensityExt};
    pub use crate::energy::barrier::{
        barrier_in_subspace, cross_norm_squared_derivatives, edge_edge_mollifier, ipc_barrier,
        ipc_barrier_value, project_coords, project_in_basis, squared_activation,
    };
    pub use crate::energy::closest_point::{
        DistanceType, SquaredDistanceKernel, SubspaceKernel, edge_edge_type, point_triangle_type,
        squared_distance, squared_distance_gradient, squared_distance_kernel,
        squared_distance_subspace,
    };
    pub use crate::error::{Error, Result, positive_parameter};
    pub use crate::evaluation::{
        DensityEvaluation, Evaluation, Need, StencilEvaluation, VertexEvaluation,
    };
    pub use crate::isotropic::{I1JDerivatives, Invariants, IsotropicDensity};
    pub use crate::lame::Lame;
    pub use crate::math::*;
    pub use crate::projection::{
        Projection, StretchHessian, project_isotropic, project_isotropic_in_place,
        project_symmetric, project_symmetric_in_place,
    };
    pub use crate::scalar::Real;
    pub use crate::stencil::{Stencil, StencilExt};
    pub use crate::stretch::{self, StretchDensity, Stretches};
    pub use crate::tet4::Tet4;
    pub use crate::{fiber_kernels, stretch_kernels};
    pub use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};
}

/// Setting up and running simulations.
pub mod sim {
    /// Everything needed to build a [`System`](crate::System) and step it:
    /// `use ergon::sim::prelude::*;` (the energy [prelude](crate::prelude),
    /// the system, mesh generators, the integrators and the [`Integrator`](crate::integrator::Integrator)
    /// trait whose `step` they share).
    ///
    /// ```
    /// use ergon::sim::prelude::*;
    /// use ergon::energies::NeoHookean;
    ///
    /// let mut sys = System::new();
    /// let mesh = tet_box([2, 1, 1], Vector3::new(2.0, 1.0, 1.0));
    /// sys.add_tet_mesh("beam", &mesh, NeoHookean::new(Lame::from_young_poisson(1e5, 0.3)?), 100.0)?;
    /// sys.fix_vertex(0)?;
    /// sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
    /// let mut euler = ImplicitEuler::default();
    /// assert!(euler.step(&mut sys, 0.01)?.converged);
    /// # Ok::<(), ergon::Error>(())
    /// ```
    pub mod prelude {
        pub use crate::explicit::{RungeKutta, SymplecticEuler};
        pub use crate::implicit_euler::ImplicitEuler;
        pub use crate::integrator::{Dynamics, Integrator};
        pub use crate::linearized_implicit_euler::LinearizedImplicitEuler;
        pub use crate::mesh::{TetMesh, tet_box};
        pub use crate::newton::{Newton, NewtonSettings, ProjectionPolicy};
        pub use crate::prelude::*;
        pub use crate::quasi_static::QuasiStatic;
        pub use crate::report::StepReport;
        pub use crate::system::System;
        pub use crate::vbd::{Vbd, VbdSettings};
        pub use crate::xpbd::Xpbd;
    }
}

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
