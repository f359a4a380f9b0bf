//! Adapters from densities, stencils and triangles to the flat [`Target`].

use super::engine::Target;
use crate::ad;
use crate::density::{EnergyDensity, EnergyDensityExt};
use crate::evaluation::Need;
use crate::projection::Projection;
use crate::stencil::{Stencil, StencilExt, unflatten};
use crate::tri3::Tri3;
use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector2, Vector3};

const AXES: [&str; 3] = ["x", "y", "z"];

/// `a::b::Tet4<c::NeoHookean>` → `Tet4<NeoHookean>`.
pub(crate) fn short_type_name<T: ?Sized>() -> String {
    let full = std::any::type_name::<T>();
    let mut out = String::with_capacity(full.len());
    let mut token = String::new();
    let flush = |token: &mut String, out: &mut String| {
        out.push_str(token.rsplit("::").next().unwrap_or(""));
        token.clear();
    };
    for c in full.chars() {
        if c.is_alphanumeric() || c == '_' || c == ':' {
            token.push(c);
        } else {
            flush(&mut token, &mut out);
            out.push(c);
        }
    }
    flush(&mut token, &mut out);
    out
}

fn vector(v: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(v)
}

fn matrix(n: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(n, n, v)
}

/// ℓ of a point set with `dim` coordinates per point: the largest extent of
/// its bounding box, else its largest coordinate, else 1.
fn points_length_scale(x: &[f64], dim: usize) -> f64 {
    let spread = (0..dim)
        .map(|a| {
            let axis = x.iter().skip(a).step_by(dim);
            let (lo, hi) = axis.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
            hi - lo
        })
        .fold(0.0, f64::max);
    let largest = x.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    [spread, largest, 1.0]
        .into_iter()
        .find(|&v| v > 0.0)
        .unwrap_or(1.0)
}

/// A density ψ on vec(F) (column-major, D² coordinates).
pub(crate) struct DensityTarget<'a, M, const D: usize, const DD: usize>(pub &'a M);

impl<M: EnergyDensity, const D: usize, const DD: usize> DensityTarget<'_, M, D, DD> {
    fn f(x: &[f64]) -> SMatrix<f64, D, D> {
        SMatrix::from_column_slice(x)
    }
}

impl<M: EnergyDensity, const D: usize, const DD: usize> Target for DensityTarget<'_, M, D, DD> {
    fn description(&self) -> String {
        format!("energy density {} in {D}D", short_type_name::<M>())
    }
    fn dimension(&self) -> usize {
        DD
    }
    fn length_scale(&self, x: &[f64]) -> f64 {
        let m = x.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        if m > 0.0 { m } else { 1.0 }
    }
    fn energy(&self, x: &[f64]) -> f64 {
        self.0.psi(&Self::f(x))
    }
    fn gradient(&self, x: &[f64]) -> DVector<f64> {
        vector(self.0.first_piola(&Self::f(x)).as_slice())
    }
    fn hessian(&self, x: &[f64]) -> DMatrix<f64> {
        let a: SMatrix<f64, DD, DD> = self.0.tangent(&Self::f(x));
        matrix(DD, a.as_slice())
    }
    fn combined(&self, x: &[f64]) -> Option<(&'static str, f64, DVector<f64>, DMatrix<f64>)> {
        let (psi, p, a) = self.0.psi_stress_tangent::<D, DD>(&Self::f(x));
        Some((
            "evaluate(Need::Hessian(Projection::None))",
            psi,
            vector(p.as_slice()),
            matrix(DD, a.as_slice()),
        ))
    }
    fn ad(&self, x: &[f64]) -> (f64, DVector<f64>, DMatrix<f64>) {
        let (psi, p, a) = ad::psi_stress_tangent::<M, D, DD>(self.0, &Self::f(x));
        (psi, vector(p.as_slice()), matrix(DD, a.as_slice()))
    }
    fn is_ad_default(&self, x: &[f64]) -> bool {
        density_is_ad_default::<M, D, DD>(self.0, &Self::f(x))
    }
    fn coordinate_name(&self, i: usize) -> String {
        format!("F[({},{})]", i % D, i / D)
    }
    fn gradient_name(&self, i: usize) -> String {
        format!("P[({},{})]", i % D, i / D)
    }
    fn hessian_name(&self, i: usize, j: usize) -> String {
        format!("dP[({},{})]/dF[({},{})]", i % D, i / D, j % D, j / D)
    }
}

/// `evaluate` of `m` is bit-identical to `ad::evaluate` at `f` (gradient
/// and exact Hessian requests).
fn density_is_ad_default<M: EnergyDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> bool {
    let exact = Need::Hessian(Projection::None);
    m.evaluate::<D, DD>(f, Need::Gradient) == ad::evaluate(m, f, Need::Gradient)
        && m.evaluate::<D, DD>(f, exact) == ad::evaluate(m, f, exact)
}

fn point_coordinate(i: usize, dim: usize) -> String {
    format!("x{}.{}", i / dim, AXES[i % dim])
}

/// A 3D stencil on its K = 3N flat coordinates.
pub(crate) struct StencilTarget<'a, S, const N: usize, const K: usize>(pub &'a S);

impl<S: Stencil<N, K>, const N: usize, const K: usize> StencilTarget<'_, S, N, K> {
    fn points(x: &[f64]) -> [Vector3<f64>; N] {
        unflatten(&SVector::<f64, K>::from_column_slice(x))
    }
}

impl<S: Stencil<N, K>, const N: usize, const K: usize> Target for StencilTarget<'_, S, N, K> {
    fn description(&self) -> String {
        format!(
            "stencil {} over {N} vertices ({K} coordinates)",
            short_type_name::<S>()
        )
    }
    fn dimension(&self) -> usize {
        K
    }
    fn length_scale(&self, x: &[f64]) -> f64 {
        points_length_scale(x, 3)
    }
    fn energy(&self, x: &[f64]) -> f64 {
        self.0.energy(&Self::points(x))
    }
    fn gradient(&self, x: &[f64]) -> DVector<f64> {
        vector(self.0.gradient(&Self::points(x)).as_slice())
    }
    fn hessian(&self, x: &[f64]) -> DMatrix<f64> {
        matrix(K, self.0.hessian(&Self::points(x)).as_slice())
    }
    fn combined(&self, x: &[f64]) -> Option<(&'static str, f64, DVector<f64>, DMatrix<f64>)> {
        let (e, g, h) = self.0.energy_gradient_hessian(&Self::points(x));
        Some((
            "evaluate(Need::Hessian(Projection::None))",
            e,
            vector(g.as_slice()),
            matrix(K, h.as_slice()),
        ))
    }
    fn ad(&self, x: &[f64]) -> (f64, DVector<f64>, DMatrix<f64>) {
        let (e, g, h) = ad::stencil_energy_gradient_hessian(self.0, &Self::points(x));
        (e, vector(g.as_slice()), matrix(K, h.as_slice()))
    }
    fn is_ad_default(&self, x: &[f64]) -> bool {
        let p = Self::points(x);
        let exact = Need::Hessian(Projection::None);
        self.0.evaluate(&p, Need::Gradient) == ad::evaluate_stencil(self.0, &p, Need::Gradient)
            && self.0.evaluate(&p, exact) == ad::evaluate_stencil(self.0, &p, exact)
    }
    fn coordinate_name(&self, i: usize) -> String {
        point_coordinate(i, 3)
    }
    fn gradient_name(&self, i: usize) -> String {
        format!("gradient[{i}] ({})", point_coordinate(i, 3))
    }
    fn hessian_name(&self, i: usize, j: usize) -> String {
        format!(
            "hessian[({i},{j})] ({}, {})",
            point_coordinate(i, 3),
            point_coordinate(j, 3)
        )
    }
}

/// A plane-strain triangle on its 6 flat coordinates.
pub(crate) struct Tri3Target<'a, M>(pub &'a Tri3<M>);

fn tri_points<T: Copy>(x: &[T]) -> [Vector2<T>; 3] {
    std::array::from_fn(|a| Vector2::new(x[2 * a], x[2 * a + 1]))
}

impl<M: EnergyDensity> Target for Tri3Target<'_, M> {
    fn description(&self) -> String {
        format!(
            "{} (3 vertices in 2D, 6 coordinates)",
            short_type_name::<Tri3<M>>()
        )
    }
    fn dimension(&self) -> usize {
        6
    }
    fn length_scale(&self, x: &[f64]) -> f64 {
        points_length_scale(x, 2)
    }
    fn energy(&self, x: &[f64]) -> f64 {
        self.0.energy(&tri_points(x))
    }
    fn gradient(&self, x: &[f64]) -> DVector<f64> {
        vector(self.0.gradient(&tri_points(x)).as_slice())
    }
    fn hessian(&self, x: &[f64]) -> DMatrix<f64> {
        matrix(6, self.0.hessian(&tri_points(x)).as_slice())
    }
    fn combined(&self, _: &[f64]) -> Option<(&'static str, f64, DVector<f64>, DMatrix<f64>)> {
        None
    }
    fn ad(&self, x: &[f64]) -> (f64, DVector<f64>, DMatrix<f64>) {
        let q = SVector::<f64, 6>::from_column_slice(x);
        let (e, g, h) = num_dual::hessian(|q| self.0.energy(&tri_points(q.as_slice())), &q);
        (e, vector(g.as_slice()), matrix(6, h.as_slice()))
    }
    fn is_ad_default(&self, x: &[f64]) -> bool {
        let f = self.0.deformation_gradient(&tri_points(x));
        density_is_ad_default::<M, 2, 4>(self.0.material(), &f)
    }
    fn coordinate_name(&self, i: usize) -> String {
        point_coordinate(i, 2)
    }
    fn gradient_name(&self, i: usize) -> String {
        format!("gradient[{i}] ({})", point_coordinate(i, 2))
    }
    fn hessian_name(&self, i: usize, j: usize) -> String {
        format!(
            "hessian[({i},{j})] ({}, {})",
            point_coordinate(i, 2),
            point_coordinate(j, 2)
        )
    }
}
