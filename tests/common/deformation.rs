//! proptest strategies for deformation gradients F = U diag(σ) Vᵀ with
//! det F ∈ [0.2, 5], random rotations U, V and singular values that are
//! sometimes nearly or exactly equal (shared by the material tests).
#![allow(dead_code)]

use ergon::prelude::*;
use nalgebra::{Rotation2, Rotation3, Unit};
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

/// The rotation by `angle` about `axis`.
pub fn rotation3_about(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

/// A uniformly random rotation axis and angle.
pub fn rotation3() -> impl Strategy<Value = Matrix3<f64>> {
    (-1.0..=1.0f64, 0.0..TAU, -PI..=PI).prop_map(|(z, phi, angle)| {
        let s = (1.0 - z * z).sqrt();
        rotation3_about(Vector3::new(s * phi.cos(), s * phi.sin(), z), angle)
    })
}

/// A random 2D rotation.
pub fn rotation2() -> impl Strategy<Value = Matrix2<f64>> {
    (-PI..=PI).prop_map(|angle| Rotation2::new(angle).into_inner())
}

/// Singular values with product in [0.2, 5]. Mode 0–3: generic; 4: σ₀ ≈ σ₁
/// (relative gap 10⁻¹²–10⁻⁴); 5: all nearly equal; 6: all exactly equal
/// (F a scaled rotation); 7: all one (F a rotation).
pub fn sigma<const D: usize>() -> impl Strategy<Value = SVector<f64, D>> {
    (
        0.2f64.ln()..=5f64.ln(),
        prop::array::uniform3(-0.7..=0.7f64),
        0u8..8,
        -12.0..=-4.0f64,
        any::<bool>(),
    )
        .prop_map(|(log_det, mut r, mode, gap_exponent, sign)| {
            let gap = if sign { 1.0 } else { -1.0 } * 10f64.powf(gap_exponent);
            match mode {
                4 => r[1] = r[0] + gap,
                5 => {
                    r[1] = r[0] + gap;
                    r[2] = r[0] - 0.7 * gap;
                }
                6 => r = [0.0; 3],
                7 => return SVector::repeat(1.0),
                _ => {}
            }
            let mean = r[..D].iter().sum::<f64>() / D as f64;
            SVector::from_fn(|i, _| (r[i] - mean + log_det / D as f64).exp())
        })
}

/// F = U diag(σ) Vᵀ in 3D.
pub fn deformation3() -> impl Strategy<Value = Matrix3<f64>> {
    (rotation3(), sigma::<3>(), rotation3())
        .prop_map(|(u, s, v)| u * Matrix3::from_diagonal(&s) * v.transpose())
}

/// F = U diag(σ) Vᵀ in 2D.
pub fn deformation2() -> impl Strategy<Value = Matrix2<f64>> {
    (rotation2(), sigma::<2>(), rotation2())
        .prop_map(|(u, s, v)| u * Matrix2::from_diagonal(&s) * v.transpose())
}
