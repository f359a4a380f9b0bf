//! Forward-mode second-order AD over a few variables, with a dense gradient
//! and Hessian: the strategy behind the material families' derivatives
//! (ψ̂ over (I₁, I₂, J) for [`crate::IsotropicDensity`], over the stretches
//! for [`crate::StretchDensity`], over the fiber invariants for
//! [`crate::AnisotropicDensity`]), 3 to 7 numbers.
//!
//! A [`HessDual<N>`] is a value, its gradient `[f64; N]` and its Hessian
//! `[[f64; N]; N]`. For so few variables a dense forward pass is the
//! cheapest second-order AD: every operation is a short fixed loop the
//! compiler unrolls, with no tape and no `Option` around the derivatives
//! (num-dual's `Dual2Vec`, which the families used before, checks for an
//! absent derivative in every operation and copies its nalgebra parts
//! through `memcpy`). Only the upper triangle of the Hessian is computed,
//! N(N + 1)/2 of its N² entries, and mirrored when it is read out, so the
//! result is symmetric to the bit.

use super::elementary::second_order_functions;
use super::scalar_traits::scalar_traits;
use nalgebra::{SMatrix, SVector};
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::cmp::Ordering;
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// A value with its gradient and Hessian with respect to `N` variables.
#[derive(Clone, Copy)]
pub(crate) struct HessDual<const N: usize> {
    re: f64,
    grad: [f64; N],
    /// The upper triangle (j ≥ i) of the symmetric Hessian; below it, 0.
    hess: [[f64; N]; N],
}

/// The upper triangle `[[f(i, j)]]`, j ≥ i; the strict lower triangle is
/// never computed nor read (it stays 0 and is mirrored on the way out).
/// Plain loops: `std::array::from_fn` is not always inlined, and a call per
/// operation costs more than the operation.
#[inline(always)]
fn square<const N: usize>(mut f: impl FnMut(usize, usize) -> f64) -> [[f64; N]; N] {
    let mut out = [[0.0; N]; N];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate().skip(i) {
            *x = f(i, j);
        }
    }
    out
}

/// `[f(i)]`, like [`square`].
#[inline(always)]
fn line<const N: usize>(mut f: impl FnMut(usize) -> f64) -> [f64; N] {
    let mut out = [0.0; N];
    for (i, x) in out.iter_mut().enumerate() {
        *x = f(i);
    }
    out
}

impl<const N: usize> HessDual<N> {
    /// A constant (zero derivatives).
    #[inline(always)]
    pub(crate) fn constant(re: f64) -> Self {
        Self {
            re,
            grad: [0.0; N],
            hess: [[0.0; N]; N],
        }
    }

    /// Variable `k` of `N` with value `re` (gradient e_k, Hessian 0).
    #[inline(always)]
    pub(crate) fn variable(re: f64, k: usize) -> Self {
        let mut x = Self::constant(re);
        x.grad[k] = 1.0;
        x
    }

    /// φ(self) with φ(self.re) = `f0`, φ' = `f1`, φ'' = `f2`:
    /// ∇φ = φ' ∇v, ∇²φ = φ' ∇²v + φ'' ∇v ∇vᵀ.
    #[inline(always)]
    fn unary(&self, f0: f64, f1: f64, f2: f64) -> Self {
        let (g, h) = (&self.grad, &self.hess);
        Self {
            re: f0,
            grad: line(|i| f1 * g[i]),
            hess: square(|i, j| f1 * h[i][j] + f2 * g[i] * g[j]),
        }
    }

    /// All parts times `c`.
    #[inline(always)]
    fn scaled(&self, re: f64, c: f64) -> Self {
        Self {
            re,
            grad: line(|i| c * self.grad[i]),
            hess: square(|i, j| c * self.hess[i][j]),
        }
    }
}

/// The value, gradient and Hessian of `y(v)` at `x` by one forward pass of
/// [`HessDual<N>`] (`v` the `N` variables): what `num_dual::hessian`
/// returns, from the dense dual.
#[inline(always)]
pub(crate) fn hessian<const N: usize>(
    y: impl FnOnce(&SVector<HessDual<N>, N>) -> HessDual<N>,
    x: &SVector<f64, N>,
) -> (f64, SVector<f64, N>, SMatrix<f64, N, N>) {
    let v = SVector::<HessDual<N>, N>::from_fn(|k, _| HessDual::variable(x[k], k));
    let y = y(&v);
    (
        y.re,
        SVector::from_column_slice(&y.grad),
        SMatrix::from_fn(|i, j| y.hess[i.min(j)][i.max(j)]),
    )
}

impl<const N: usize> Add for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            re: self.re + b.re,
            grad: line(|i| self.grad[i] + b.grad[i]),
            hess: square(|i, j| self.hess[i][j] + b.hess[i][j]),
        }
    }
}

impl<const N: usize> Sub for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self {
            re: self.re - b.re,
            grad: line(|i| self.grad[i] - b.grad[i]),
            hess: square(|i, j| self.hess[i][j] - b.hess[i][j]),
        }
    }
}

impl<const N: usize> Mul for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        Self::product(&self, &b)
    }
}

impl<const N: usize> Div for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        Self::quotient(&self, &b)
    }
}

impl<const N: usize> HessDual<N> {
    /// ∇(ab) = a∇b + b∇a, ∇²(ab) = a∇²b + b∇²a + ∇a∇bᵀ + ∇b∇aᵀ.
    #[inline(always)]
    fn product(a: &Self, b: &Self) -> Self {
        let (ga, gb) = (&a.grad, &b.grad);
        Self {
            re: a.re * b.re,
            grad: line(|i| a.re * gb[i] + b.re * ga[i]),
            hess: square(|i, j| {
                a.re * b.hess[i][j] + b.re * a.hess[i][j] + (ga[i] * gb[j] + gb[i] * ga[j])
            }),
        }
    }

    /// q = a/b from q b = a: ∇q = (∇a − q∇b)/b,
    /// ∇²q = (∇²a − q∇²b − ∇q∇bᵀ − ∇b∇qᵀ)/b.
    #[inline(always)]
    fn quotient(a: &Self, b: &Self) -> Self {
        let r = b.re.recip();
        let q = a.re * r;
        let gb = &b.grad;
        let gq: [f64; N] = line(|i| (a.grad[i] - q * gb[i]) * r);
        Self {
            re: q,
            grad: gq,
            hess: square(|i, j| {
                (a.hess[i][j] - q * b.hess[i][j] - (gq[i] * gb[j] + gb[i] * gq[j])) * r
            }),
        }
    }
}

impl<const N: usize> Rem for HessDual<N> {
    type Output = Self;
    /// a mod b = a − b trunc(a/b), differentiated where trunc is locally
    /// constant.
    #[inline]
    fn rem(self, b: Self) -> Self {
        let q = (self.re / b.re).trunc();
        Self {
            re: self.re % b.re,
            grad: line(|i| self.grad[i] - q * b.grad[i]),
            hess: square(|i, j| self.hess[i][j] - q * b.hess[i][j]),
        }
    }
}

impl<const N: usize> Neg for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scaled(-self.re, -1.0)
    }
}

impl<const N: usize> Neg for &HessDual<N> {
    type Output = HessDual<N>;
    #[inline(always)]
    fn neg(self) -> HessDual<N> {
        -*self
    }
}

impl<const N: usize> Add<f64> for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, c: f64) -> Self {
        Self {
            re: self.re + c,
            ..self
        }
    }
}

impl<const N: usize> Sub<f64> for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, c: f64) -> Self {
        Self {
            re: self.re - c,
            ..self
        }
    }
}

impl<const N: usize> Mul<f64> for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, c: f64) -> Self {
        self.scaled(self.re * c, c)
    }
}

impl<const N: usize> Div<f64> for HessDual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, c: f64) -> Self {
        self.scaled(self.re / c, c.recip())
    }
}

impl<const N: usize> Rem<f64> for HessDual<N> {
    type Output = Self;
    /// a mod c: the derivatives of a, the value a.re mod c.
    #[inline]
    fn rem(self, c: f64) -> Self {
        Self {
            re: self.re % c,
            ..self
        }
    }
}

scalar_traits!([const N: usize] HessDual<N>);

impl<const N: usize> fmt::Debug for HessDual<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("HessDual")
            .field("re", &self.re)
            .field("grad", &self.grad)
            .field("hess", &self.hess)
            .finish()
    }
}

impl<const N: usize> fmt::Display for HessDual<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} + {:?}ε + {:?}ε²/2", self.re, self.grad, self.hess)
    }
}

impl<const N: usize> DualNum for HessDual<N> {
    type Primitive = f64;
    const NDERIV: usize = 2;
    type InnerDual = f64;

    #[inline]
    fn from_re(re: f64) -> Self {
        Self::constant(re)
    }

    #[inline]
    fn scale(self, factor: &f64) -> Self {
        self * *factor
    }

    /// θ = atan2(a, b), r² = a² + b²: θ_a = b/r², θ_b = −a/r²,
    /// θ_aa = −2ab/r⁴ = −θ_bb, θ_ab = (a² − b²)/r⁴.
    #[inline]
    fn atan2(&self, other: Self) -> Self {
        let (a, b) = (self.re, other.re);
        let r2 = (a * a + b * b).recip();
        let (da, db) = (b * r2, -a * r2);
        let (daa, dab) = (-2.0 * a * b * r2 * r2, (a * a - b * b) * r2 * r2);
        let (ga, gb) = (&self.grad, &other.grad);
        Self {
            re: a.atan2(b),
            grad: line(|i| da * ga[i] + db * gb[i]),
            hess: square(|i, j| {
                da * self.hess[i][j]
                    + db * other.hess[i][j]
                    + daa * (ga[i] * ga[j] - gb[i] * gb[j])
                    + dab * (ga[i] * gb[j] + gb[i] * ga[j])
            }),
        }
    }

    second_order_functions!(unary);
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// A function through every operator and a few elementary functions,
    /// generic over the scalar.
    fn y<T: crate::Real>(v: &SVector<T, 3>) -> T {
        let (a, b, c) = (v[0], v[1], v[2]);
        (a * b - c / a + b.ln() * c.sqrt()) * (a.exp() - b) / (c + 2.0) + a.atan2(b) * 3.0
            - (b * c).powf(1.7)
            + -a.cbrt()
    }

    #[test]
    fn matches_num_dual_and_the_hessian_is_exactly_symmetric() {
        for x in [
            Vector3::new(0.7, 1.3, 2.1),
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(-0.4, 0.2, 5.0),
        ] {
            let (e, g, h) = hessian(y, &x);
            let (e0, g0, h0) = num_dual::hessian(|v| y(&v), &x);
            let scale = h0.amax().max(1.0);
            assert!((e - e0).abs() <= 1e-14 * e0.abs().max(1.0), "{e} vs {e0}");
            assert!((g - g0).amax() <= 1e-14 * g0.amax().max(1.0), "{g} vs {g0}");
            assert!((h - h0).amax() <= 1e-13 * scale, "{h} vs {h0}");
            assert_eq!(h, h.transpose());
        }
    }
}
