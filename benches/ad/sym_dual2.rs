//! A second-order forward-mode dual number with a packed symmetric Hessian.
//!
//! `SymDual2<N, H>` carries a value v, its gradient ∇v (N entries) and the
//! upper triangle of its Hessian ∇²v (H = N(N+1)/2 entries, row-major:
//! (0,0), (0,1), …, (0,N−1), (1,1), …). Compared with num-dual's
//! `Dual2Vec`, which stores the full N×N Hessian behind an `Option`, it
//!
//! - stores and computes only the H = N(N+1)/2 unique second derivatives
//!   (45 instead of 81 for N = 9);
//! - tracks a [`Kind`] per number: constants (no derivatives) scale or shift
//!   the other operand, and numbers that are affine in the variables (zero
//!   Hessian, e.g. the entries of F) skip the terms a·∇²b of the product rule.
//!   These branches depend only on the program's structure, so they are
//!   perfectly predicted;
//! - uses plain arrays, no `Option`, no nalgebra generics.
//!
//! It implements [`num_dual::DualNum`] with `Primitive = f64`, hence
//! `ergon::Real`, so any energy written against `T: Real` runs with it.
//! Every elementary function uses the same derivative formulas as num-dual's
//! second-order types (the library's `src/ad/elementary.rs`, mounted by this
//! bench); the bench checks it against `num_dual::hessian` before timing it.

use super::elementary::second_order_functions;
use super::scalar_traits::scalar_traits;
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::cmp::Ordering;
use std::fmt;
use std::iter::{Product, Sum};
use std::mem::MaybeUninit;
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// Which parts of a [`SymDual2`] can be nonzero (ordered: Const < Affine < Full).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Kind {
    /// No derivatives: gradient and Hessian are zero (their storage is uninitialized).
    Const,
    /// Affine in the variables: the Hessian is zero (its storage is uninitialized).
    Affine,
    /// Gradient and Hessian both stored.
    Full,
}

/// Value, gradient and packed upper-triangular Hessian in N variables
/// (H must equal N(N+1)/2). See the module documentation.
///
/// Invariant (upheld by every constructor, relied on by [`Self::g`] and
/// [`Self::h`]): `grad` is initialized iff `kind >= Affine`, `hess` iff
/// `kind == Full`. Leaving the unused parts uninitialized is what makes
/// constants and affine numbers cheap to create and copy.
#[derive(Clone, Copy)]
pub(crate) struct SymDual2<const N: usize, const H: usize> {
    re: f64,
    kind: Kind,
    /// ∂v/∂xᵢ.
    grad: MaybeUninit<[f64; N]>,
    /// ∂²v/∂xᵢ∂xⱼ, i ≤ j, row-major packed.
    hess: MaybeUninit<[f64; H]>,
}

/// `[f(0), …, f(N−1)]`, written once without a prior zero fill.
#[inline(always)]
fn fill<const N: usize>(mut f: impl FnMut(usize) -> f64) -> MaybeUninit<[f64; N]> {
    let mut out = MaybeUninit::<[f64; N]>::uninit();
    let p = out.as_mut_ptr().cast::<f64>();
    for i in 0..N {
        // SAFETY: i < N, in bounds of the [f64; N] behind `p`.
        unsafe { p.add(i).write(f(i)) };
    }
    out
}

/// The packed upper triangle `[f(k, i, j)]`, k the index of (i, j), i ≤ j
/// (row-major), written once without a prior zero fill.
#[inline(always)]
fn fill_packed<const N: usize, const H: usize>(
    mut f: impl FnMut(usize, usize, usize) -> f64,
) -> MaybeUninit<[f64; H]> {
    let mut out = MaybeUninit::<[f64; H]>::uninit();
    let p = out.as_mut_ptr().cast::<f64>();
    let mut k = 0;
    for i in 0..N {
        for j in i..N {
            // SAFETY: k < N(N+1)/2 = H (checked at compile time by SIZE_OK).
            unsafe { p.add(k).write(f(k, i, j)) };
            k += 1;
        }
    }
    out
}

impl<const N: usize, const H: usize> SymDual2<N, H> {
    const SIZE_OK: () = assert!(H == N * (N + 1) / 2, "H must equal N (N + 1) / 2");

    /// A constant (no derivatives).
    #[inline(always)]
    pub(crate) fn constant(re: f64) -> Self {
        let () = Self::SIZE_OK;
        Self {
            re,
            kind: Kind::Const,
            grad: MaybeUninit::uninit(),
            hess: MaybeUninit::uninit(),
        }
    }

    /// An affine number with gradient `[g(0), …]`.
    #[inline(always)]
    fn affine(re: f64, g: impl FnMut(usize) -> f64) -> Self {
        let () = Self::SIZE_OK;
        Self {
            re,
            kind: Kind::Affine,
            grad: fill(g),
            hess: MaybeUninit::uninit(),
        }
    }

    /// A number with gradient `[g(i)]` and packed Hessian `[h(k, i, j)]`.
    #[inline(always)]
    fn full(
        re: f64,
        g: impl FnMut(usize) -> f64,
        h: impl FnMut(usize, usize, usize) -> f64,
    ) -> Self {
        let () = Self::SIZE_OK;
        let hess = fill_packed::<N, H>(h);
        Self {
            re,
            kind: Kind::Full,
            grad: fill(g),
            hess,
        }
    }

    /// The `k`-th independent variable with value `re`: ∇ = e_k, ∇² = 0.
    #[inline]
    pub(crate) fn variable(re: f64, k: usize) -> Self {
        Self::affine(re, |i| if i == k { 1.0 } else { 0.0 })
    }

    /// The gradient storage (only for `kind >= Affine`).
    #[inline(always)]
    fn g(&self) -> &[f64; N] {
        assert!(self.kind >= Kind::Affine);
        // SAFETY: initialized when kind >= Affine (type invariant).
        unsafe { self.grad.assume_init_ref() }
    }

    /// The Hessian storage (only for `kind == Full`).
    #[inline(always)]
    fn h(&self) -> &[f64; H] {
        assert!(self.kind == Kind::Full);
        // SAFETY: initialized when kind == Full (type invariant).
        unsafe { self.hess.assume_init_ref() }
    }

    /// The value.
    #[inline]
    pub(crate) fn value(&self) -> f64 {
        self.re
    }

    /// Writes the gradient into `g` (length N).
    #[inline]
    pub(crate) fn write_gradient(&self, g: &mut [f64]) {
        let g: &mut [f64; N] = g.try_into().expect("gradient buffer of length N");
        *g = if self.kind == Kind::Const {
            [0.0; N]
        } else {
            *self.g()
        };
    }

    /// Writes the full symmetric Hessian into the column-major N×N buffer `h`.
    #[inline]
    pub(crate) fn write_hessian(&self, h: &mut [f64]) {
        assert_eq!(h.len(), N * N, "Hessian buffer of length N²");
        if self.kind != Kind::Full {
            h.fill(0.0);
            return;
        }
        let packed = self.h();
        let mut k = 0;
        for i in 0..N {
            for j in i..N {
                h[i + N * j] = packed[k];
                h[j + N * i] = packed[k];
                k += 1;
            }
        }
    }

    /// All parts multiplied by `c`.
    #[inline(never)]
    fn scaled(&self, c: f64) -> Self {
        match self.kind {
            Kind::Const => Self::constant(self.re * c),
            Kind::Affine => {
                let g = self.g();
                Self::affine(self.re * c, |i| c * g[i])
            }
            Kind::Full => {
                let (g, h) = (self.g(), self.h());
                Self::full(self.re * c, |i| c * g[i], |k, _, _| c * h[k])
            }
        }
    }

    /// φ(v) from φ(v.re) = f0, φ' = f1, φ'' = f2:
    /// ∇φ = f1 ∇v, ∇²φ = f1 ∇²v + f2 ∇v ∇vᵀ.
    #[inline(never)]
    fn chain_rule(&self, f0: f64, f1: f64, f2: f64) -> Self {
        match self.kind {
            Kind::Const => Self::constant(f0),
            Kind::Affine => {
                let g = self.g();
                Self::full(f0, |i| f1 * g[i], |_, i, j| f2 * g[i] * g[j])
            }
            Kind::Full => {
                let (g, h) = (self.g(), self.h());
                Self::full(f0, |i| f1 * g[i], |k, i, j| f1 * h[k] + f2 * g[i] * g[j])
            }
        }
    }

    /// a · b.
    #[inline(never)]
    fn product(a: &Self, b: &Self) -> Self {
        let re = a.re * b.re;
        // ∇(ab) = a ∇b + b ∇a,  ∇²(ab) = a ∇²b + b ∇²a + ∇a ∇bᵀ + ∇b ∇aᵀ
        match (a.kind, b.kind) {
            (Kind::Const, _) => b.scaled(a.re),
            (_, Kind::Const) => a.scaled(b.re),
            (Kind::Affine, Kind::Affine) => {
                let (ag, bg) = (a.g(), b.g());
                Self::full(
                    re,
                    |i| a.re * bg[i] + b.re * ag[i],
                    |_, i, j| ag[i] * bg[j] + bg[i] * ag[j],
                )
            }
            (Kind::Full, Kind::Affine) => {
                let (ag, bg, ah) = (a.g(), b.g(), a.h());
                Self::full(
                    re,
                    |i| a.re * bg[i] + b.re * ag[i],
                    |k, i, j| b.re * ah[k] + ag[i] * bg[j] + bg[i] * ag[j],
                )
            }
            (Kind::Affine, Kind::Full) => Self::product(b, a),
            (Kind::Full, Kind::Full) => {
                let (ag, bg, ah, bh) = (a.g(), b.g(), a.h(), b.h());
                Self::full(
                    re,
                    |i| a.re * bg[i] + b.re * ag[i],
                    |k, i, j| a.re * bh[k] + b.re * ah[k] + ag[i] * bg[j] + bg[i] * ag[j],
                )
            }
        }
    }

    /// a + s b for s = ±1 (the sum or the difference).
    #[inline(never)]
    fn sum_signed(a: &Self, b: &Self, s: f64) -> Self {
        let re = a.re + s * b.re;
        match (a.kind, b.kind) {
            (Kind::Const, Kind::Const) => Self::constant(re),
            (_, Kind::Const) => {
                let mut r = *a;
                r.re = re;
                r
            }
            (Kind::Const, _) => {
                let mut r = b.scaled(s);
                r.re = re;
                r
            }
            (Kind::Affine, Kind::Affine) => {
                let (ag, bg) = (a.g(), b.g());
                Self::affine(re, |i| ag[i] + s * bg[i])
            }
            (Kind::Full, Kind::Affine) => {
                let (ag, bg, ah) = (a.g(), b.g(), a.h());
                Self::full(re, |i| ag[i] + s * bg[i], |k, _, _| ah[k])
            }
            (Kind::Affine, Kind::Full) => {
                let (ag, bg, bh) = (a.g(), b.g(), b.h());
                Self::full(re, |i| ag[i] + s * bg[i], |k, _, _| s * bh[k])
            }
            (Kind::Full, Kind::Full) => {
                let (ag, bg, ah, bh) = (a.g(), b.g(), a.h(), b.h());
                Self::full(re, |i| ag[i] + s * bg[i], |k, _, _| ah[k] + s * bh[k])
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Arithmetic
// ---------------------------------------------------------------------------

impl<const N: usize, const H: usize> Add for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn add(self, rhs: Self) -> Self {
        Self::sum_signed(&self, &rhs, 1.0)
    }
}

impl<const N: usize, const H: usize> Sub for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, rhs: Self) -> Self {
        Self::sum_signed(&self, &rhs, -1.0)
    }
}

impl<const N: usize, const H: usize> Mul for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, rhs: Self) -> Self {
        Self::product(&self, &rhs)
    }
}

impl<const N: usize, const H: usize> Div for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn div(self, rhs: Self) -> Self {
        if rhs.kind == Kind::Const {
            self.scaled(rhs.re.recip())
        } else {
            Self::product(&self, &rhs.recip())
        }
    }
}

impl<const N: usize, const H: usize> Rem for SymDual2<N, H> {
    type Output = Self;
    /// a mod b = a − b trunc(a/b), differentiated where trunc is locally
    /// constant.
    #[inline(always)]
    fn rem(self, rhs: Self) -> Self {
        let q = (self.re / rhs.re).trunc();
        self - rhs.scaled(q)
    }
}

impl<const N: usize, const H: usize> Neg for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scaled(-1.0)
    }
}

impl<const N: usize, const H: usize> Neg for &SymDual2<N, H> {
    type Output = SymDual2<N, H>;
    #[inline(always)]
    fn neg(self) -> SymDual2<N, H> {
        self.scaled(-1.0)
    }
}

impl<const N: usize, const H: usize> Add<f64> for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, rhs: f64) -> Self {
        self.re += rhs;
        self
    }
}

impl<const N: usize, const H: usize> Sub<f64> for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, rhs: f64) -> Self {
        self.re -= rhs;
        self
    }
}

impl<const N: usize, const H: usize> Mul<f64> for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, rhs: f64) -> Self {
        self.scaled(rhs)
    }
}

impl<const N: usize, const H: usize> Div<f64> for SymDual2<N, H> {
    type Output = Self;
    #[inline(always)]
    fn div(self, rhs: f64) -> Self {
        self.scaled(rhs.recip())
    }
}

impl<const N: usize, const H: usize> Rem<f64> for SymDual2<N, H> {
    type Output = Self;
    /// a mod c: the derivatives of a, the value a.re mod c.
    #[inline(always)]
    fn rem(mut self, rhs: f64) -> Self {
        self.re %= rhs;
        self
    }
}

// ---------------------------------------------------------------------------
// num-traits
// ---------------------------------------------------------------------------

scalar_traits!([const N: usize, const H: usize] SymDual2<N, H>);

impl<const N: usize, const H: usize> fmt::Debug for SymDual2<N, H> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut d = f.debug_struct("SymDual2");
        d.field("re", &self.re).field("kind", &self.kind);
        if self.kind >= Kind::Affine {
            d.field("grad", self.g());
        }
        if self.kind == Kind::Full {
            d.field("hess_upper", self.h());
        }
        d.finish()
    }
}

impl<const N: usize, const H: usize> fmt::Display for SymDual2<N, H> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.re, f)?;
        if self.kind >= Kind::Affine {
            write!(f, " + {:?}ε", self.g())?;
        }
        if self.kind == Kind::Full {
            write!(f, " + {:?}ε²", self.h())?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// DualNum: elementary functions by the chain rule (num-dual's formulas)
// ---------------------------------------------------------------------------

impl<const N: usize, const H: usize> DualNum for SymDual2<N, H> {
    type Primitive = f64;
    const NDERIV: usize = 2;
    type InnerDual = f64;

    #[inline]
    fn from_re(re: f64) -> Self {
        Self::constant(re)
    }

    #[inline]
    fn scale(self, factor: &f64) -> Self {
        self.scaled(*factor)
    }

    #[inline]
    fn atan2(&self, other: Self) -> Self {
        let mut r = (*self / other).atan();
        r.re = self.re.atan2(other.re);
        r
    }

    second_order_functions!(chain_rule);
}
