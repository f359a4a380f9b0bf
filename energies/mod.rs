//! The built-in energy library: one file per energy.
//!
//! Each file is written exactly as a user would write their own energy: it
//! imports only `crate::prelude::*` (the public prelude; `tests/suite/public_api.rs`
//! compiles every file against `ergon::prelude` to keep it so). Copy
//! `TEMPLATE.rs` to start a new one.
//!
//! | model | ψ(F) | notes |
//! |---|---|---|
//! | [`LinearElastic`] | μ ε:ε + λ/2 tr²ε | small strain only |
//! | [`StVK`] | μ E:E + λ/2 tr²E | softens in compression |
//! | [`Corotated`] | μ‖S − I‖² + λ/2 tr²(S − I) | polar F = RS; in unsigned stretches ([`StretchDensity`](crate::StretchDensity)) |
//! | [`NeoHookean`] | μ/2(I₁ − ln I₃ − D) + λ/8 ln² I₃ | +∞ for J ≤ 0 |
//! | [`StableNeoHookean`] | μ'/2(I₁ − D) + λ'/2(J − α)² − μ'/2 ln(I₁ + 1) | finite under inversion |
//! | [`Arap`] | μ‖F − R‖² | shape only; in unsigned stretches |
//! | [`MooneyRivlin`] | C₁₀(Ī₁ − 3) + C₀₁(Ī₂ − 3) + κ/2 (J − 1)² | written in invariants ([`IsotropicDensity`](crate::IsotropicDensity)): no hand-coded kernel |
//! | [`Ogden`] | Σₚ μₚ/αₚ (Σᵢ \|σᵢ\|^αₚ − 3) − μ̃(J − 1) + κ/2 (J − 1)² | real αₚ, in signed stretches ([`StretchDensity`](crate::StretchDensity)); finite when inverted |
//! | [`SymmetricDirichlet`] | μ/4 Σᵢ (σᵢ² + σᵢ⁻² − 2) | in signed stretches; +∞ at σᵢ = 0 |
//! | [`HolzapfelGasserOgden`] | Neo-Hookean + Σ_f k₁/(2k₂)(exp(k₂⟨E_f⟩²) − 1), E_f = κ(I₁ − 3) + (1 − 3κ)(I_f − 1) | fibers a (I₄), b (I₆), in anisotropic invariants ([`AnisotropicDensity`](crate::AnisotropicDensity)) |
//!
//! Discrete stencils ([`Stencil`](crate::Stencil)s over a few vertices, all
//! with hand-coded gradients and Hessians; `k` is `with_stiffness`, default 1):
//!
//! | stencil | vertices | E(x) | XPBD: E = ½ k_C C² |
//! |---|---|---|---|
//! | [`Distance`] | 2 | k (1 − ‖e‖/‖ē‖)² ‖ē‖ | C = ‖e‖ − ‖ē‖, k_C = 2k/‖ē‖ |
//! | [`Area`] | 3 | k (1 − A/Ā)² Ā | C = A − Ā, k_C = 2k/Ā |
//! | [`DihedralBending`] | 4 | k (θ − θ̄)² ‖ē‖/h̄ₑ, θ signed | C = θ − θ̄, k_C = 2k‖ē‖/h̄ₑ |
//! | [`Spring`] | 2 | k/2 (‖e‖ − L)² | C = ‖e‖ − L, k_C = k |
//! | [`VolumePreservation`] | 4 | k (V − V̄)²/\|V̄\|, V signed | C = V − V̄, k_C = 2k/\|V̄\| |
//! | [`Anchor`] | 1 | k/2 ‖x − p‖² | not translation invariant |
//! | [`HalfSpaceBarrier`] | 1 | −κ (d − d̂)² ln(d/d̂), d = n·x − o | +∞ for d ≤ 0 |
//! | [`PointTriangleDistance`] | 4 | s = d²(point, triangle), classified | — |
//! | [`EdgeEdgeDistance`] | 4 | s = d²(edge, edge), classified | — |
//! | [`PointTriangleBarrier`] | 4 | −κ (s − ŝ)² ln(s/ŝ), ŝ = d̂² | +∞ for s ≤ 0 |
//! | [`EdgeEdgeBarrier`] | 4 | m(‖a × b‖²) · −κ (s − ŝ)² ln(s/ŝ) | mollified near parallel |

mod anchor;
mod arap;
mod area;
mod corotated;
mod dihedral_bending;
mod distance;
mod edge_edge_barrier;
mod edge_edge_distance;
mod half_space_barrier;
mod holzapfel_gasser_ogden;
mod linear_elastic;
mod mooney_rivlin;
mod neo_hookean;
mod ogden;
mod point_triangle_barrier;
mod point_triangle_distance;
mod spring;
mod stable_neo_hookean;
mod stvk;
mod symmetric_dirichlet;
mod volume_preservation;

pub use anchor::Anchor;
pub use arap::Arap;
pub use area::Area;
pub use corotated::Corotated;
pub use dihedral_bending::DihedralBending;
pub use distance::Distance;
pub use edge_edge_barrier::EdgeEdgeBarrier;
pub use edge_edge_distance::EdgeEdgeDistance;
pub use half_space_barrier::HalfSpaceBarrier;
pub use holzapfel_gasser_ogden::HolzapfelGasserOgden;
pub use linear_elastic::LinearElastic;
pub use mooney_rivlin::MooneyRivlin;
pub use neo_hookean::NeoHookean;
pub use ogden::Ogden;
pub use point_triangle_barrier::PointTriangleBarrier;
pub use point_triangle_distance::PointTriangleDistance;
pub use spring::Spring;
pub use stable_neo_hookean::StableNeoHookean;
pub use stvk::StVK;
pub use symmetric_dirichlet::SymmetricDirichlet;
pub use volume_preservation::VolumePreservation;
