//! Forward-mode first-order AD with a dense, fixed-width gradient: the
//! strategy behind the gradient-only requests ([`crate::ad::first_piola`],
//! [`crate::ad::stencil_gradient`], and `evaluate(Need::Gradient)` of a
//! ψ-only material or stencil).
//!
//! A [`GradDual<N>`] is a value and its gradient with respect to N
//! variables, `[f64; N]`: no tape, no thread-local state, no `Option`
//! around the derivative (num-dual's `DualVec` checks for an absent
//! derivative in every operation). One evaluation of ψ(F) over F's D²
//! entries gives P = ∂ψ/∂F in one pass, and every operation is a short loop
//! over N lanes that the compiler unrolls and vectorizes. That makes it the
//! fastest of ergon's strategies for a gradient alone: measured on a J-only
//! fluid ψ and a ψ-only Neo-Hookean, 5–6× faster than the reverse sweep of
//! the second-order tape it replaced (BENCHMARKS.md, "MPM").

use super::elementary::second_order_functions;
use super::scalar_traits::scalar_traits;
use nalgebra::SVector;
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::cmp::Ordering;
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// A value and its gradient with respect to `N` variables.
#[derive(Clone, Copy)]
pub(crate) struct GradDual<const N: usize> {
    re: f64,
    eps: [f64; N],
}

impl<const N: usize> GradDual<N> {
    /// A constant (zero gradient).
    #[inline(always)]
    pub(crate) fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }

    /// Variable `k` of `N` with value `re` (gradient e_k).
    #[inline(always)]
    pub(crate) fn variable(re: f64, k: usize) -> Self {
        let mut eps = [0.0; N];
        eps[k] = 1.0;
        Self { re, eps }
    }

    /// The value.
    #[inline(always)]
    pub(crate) fn value(&self) -> f64 {
        self.re
    }

    /// The gradient.
    #[inline(always)]
    pub(crate) fn gradient(&self) -> &[f64; N] {
        &self.eps
    }

    /// φ(self) with φ(self.re) = `re`, φ' = `d` (φ'' is not needed).
    #[inline(always)]
    fn unary(&self, re: f64, d: f64, _h: f64) -> Self {
        Self {
            re,
            eps: self.eps.map(|e| d * e),
        }
    }

    /// φ(a, b) with value `re` and partial derivatives `da`, `db`.
    #[inline(always)]
    fn binary(a: &Self, b: &Self, re: f64, da: f64, db: f64) -> Self {
        Self {
            re,
            eps: std::array::from_fn(|k| da * a.eps[k] + db * b.eps[k]),
        }
    }
}

/// The value and gradient of `y(v)` at `x` by one forward pass of
/// [`GradDual<N>`] (`v` the `N` variables): what `num_dual::gradient`
/// returns, from the dense dual.
#[inline(always)]
pub(crate) fn gradient<const N: usize>(
    y: impl FnOnce(&SVector<GradDual<N>, N>) -> GradDual<N>,
    x: &SVector<f64, N>,
) -> (f64, SVector<f64, N>) {
    let v = SVector::<GradDual<N>, N>::from_fn(|k, _| GradDual::variable(x[k], k));
    let y = y(&v);
    (y.re, SVector::from_column_slice(&y.eps))
}

impl<const N: usize> Add for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Self {
            re: self.re + b.re,
            eps: std::array::from_fn(|k| self.eps[k] + b.eps[k]),
        }
    }
}

impl<const N: usize> Sub for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Self {
            re: self.re - b.re,
            eps: std::array::from_fn(|k| self.eps[k] - b.eps[k]),
        }
    }
}

impl<const N: usize> Mul for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        Self::binary(&self, &b, self.re * b.re, b.re, self.re)
    }
}

impl<const N: usize> Div for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        let r = b.re.recip();
        let q = self.re * r;
        Self::binary(&self, &b, q, r, -q * r)
    }
}

impl<const N: usize> Rem for GradDual<N> {
    type Output = Self;
    /// a mod b = a − b trunc(a/b), differentiated where trunc is locally
    /// constant.
    #[inline]
    fn rem(self, b: Self) -> Self {
        let q = (self.re / b.re).trunc();
        Self::binary(&self, &b, self.re % b.re, 1.0, -q)
    }
}

impl<const N: usize> Neg for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self {
            re: -self.re,
            eps: self.eps.map(|e| -e),
        }
    }
}

impl<const N: usize> Neg for &GradDual<N> {
    type Output = GradDual<N>;
    #[inline(always)]
    fn neg(self) -> GradDual<N> {
        -*self
    }
}

impl<const N: usize> Add<f64> for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, c: f64) -> Self {
        Self {
            re: self.re + c,
            ..self
        }
    }
}

impl<const N: usize> Sub<f64> for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, c: f64) -> Self {
        Self {
            re: self.re - c,
            ..self
        }
    }
}

impl<const N: usize> Mul<f64> for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, c: f64) -> Self {
        self.unary(self.re * c, c, 0.0)
    }
}

impl<const N: usize> Div<f64> for GradDual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, c: f64) -> Self {
        self.unary(self.re / c, c.recip(), 0.0)
    }
}

impl<const N: usize> Rem<f64> for GradDual<N> {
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

scalar_traits!([const N: usize] GradDual<N>);

impl<const N: usize> fmt::Debug for GradDual<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GradDual")
            .field("re", &self.re)
            .field("eps", &self.eps)
            .finish()
    }
}

impl<const N: usize> fmt::Display for GradDual<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} + {:?}ε", self.re, self.eps)
    }
}

impl<const N: usize> DualNum for GradDual<N> {
    type Primitive = f64;
    const NDERIV: usize = 1;
    type InnerDual = f64;

    #[inline]
    fn from_re(re: f64) -> Self {
        Self::constant(re)
    }

    #[inline]
    fn scale(self, factor: &f64) -> Self {
        self * *factor
    }

    /// θ = atan2(a, b): ∂θ/∂a = b/r², ∂θ/∂b = −a/r² (r² = a² + b²).
    #[inline]
    fn atan2(&self, other: Self) -> Self {
        let (a, b) = (self.re, other.re);
        let r2 = (a * a + b * b).recip();
        Self::binary(self, &other, a.atan2(b), b * r2, -a * r2)
    }

    second_order_functions!(unary);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_rule_and_chain_rule() {
        let [x, y] = [GradDual::<2>::variable(2.0, 0), GradDual::variable(3.0, 1)];
        // w = x y + ln(x) / y: ∂x = y + 1/(x y), ∂y = x − ln(x)/y².
        let w = x * y + x.ln() / y;
        let (xr, yr) = (2.0f64, 3.0f64);
        assert_eq!(w.value(), xr * yr + xr.ln() / yr);
        let g = w.gradient();
        assert!((g[0] - (yr + 1.0 / (xr * yr))).abs() < 1e-15);
        assert!((g[1] - (xr - xr.ln() / (yr * yr))).abs() < 1e-15);
    }
}
