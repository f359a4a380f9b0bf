//! The num-traits / num-dual plumbing shared by ergon's second-order
//! scalars (the tape's `TapeDual`, and the dense `SymDual2` of
//! `benches/ad`, which mounts this file): everything that follows from a
//! value `re: f64`, a `constant(f64)` constructor and the arithmetic
//! operators on `Self` and `f64`.
//! Comparisons look at the value only.

/// `a op &b`, `&a op b` and `&a op &b` forwarded to `a op b` (the type is
/// `Copy`).
macro_rules! forward_ref_binop {
    ([$($g:tt)*] $t:ty; $tr:ident $m:ident) => {
        impl<'a, $($g)*> $tr<&'a $t> for $t {
            type Output = $t;
            #[inline]
            fn $m(self, rhs: &'a $t) -> $t {
                $tr::$m(self, *rhs)
            }
        }
        impl<$($g)*> $tr<$t> for &$t {
            type Output = $t;
            #[inline]
            fn $m(self, rhs: $t) -> $t {
                $tr::$m(*self, rhs)
            }
        }
        impl<'a, $($g)*> $tr<&'a $t> for &$t {
            type Output = $t;
            #[inline]
            fn $m(self, rhs: &'a $t) -> $t {
                $tr::$m(*self, *rhs)
            }
        }
    };
}

/// `a op= b` as `a = a op b`, for `Self` and `f64` right-hand sides.
macro_rules! assign_op {
    ([$($g:tt)*] $t:ty; $tr:ident $m:ident $op:tt) => {
        impl<$($g)*> $tr for $t {
            #[inline]
            fn $m(&mut self, rhs: Self) {
                *self = *self $op rhs;
            }
        }
        impl<$($g)*> $tr<f64> for $t {
            #[inline]
            fn $m(&mut self, rhs: f64) {
                *self = *self $op rhs;
            }
        }
    };
}

/// The traits `DualNum` needs beyond the arithmetic and the elementary
/// functions, for the scalar type `$t` with generic parameters `[$g]`.
macro_rules! scalar_traits {
    ([$($g:tt)*] $t:ty) => {
        $crate::ad::scalar_traits::forward_ref_binop!([$($g)*] $t; Add add);
        $crate::ad::scalar_traits::forward_ref_binop!([$($g)*] $t; Sub sub);
        $crate::ad::scalar_traits::forward_ref_binop!([$($g)*] $t; Mul mul);
        $crate::ad::scalar_traits::forward_ref_binop!([$($g)*] $t; Div div);
        $crate::ad::scalar_traits::forward_ref_binop!([$($g)*] $t; Rem rem);
        $crate::ad::scalar_traits::assign_op!([$($g)*] $t; AddAssign add_assign +);
        $crate::ad::scalar_traits::assign_op!([$($g)*] $t; SubAssign sub_assign -);
        $crate::ad::scalar_traits::assign_op!([$($g)*] $t; MulAssign mul_assign *);
        $crate::ad::scalar_traits::assign_op!([$($g)*] $t; DivAssign div_assign /);
        $crate::ad::scalar_traits::assign_op!([$($g)*] $t; RemAssign rem_assign %);

        impl<$($g)*> Inv for $t {
            type Output = Self;
            #[inline]
            fn inv(self) -> Self {
                self.recip()
            }
        }

        impl<$($g)*> Sum for $t {
            fn sum<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::zero(), |s, x| s + x)
            }
        }

        impl<'a, $($g)*> Sum<&'a $t> for $t {
            fn sum<I: Iterator<Item = &'a Self>>(iter: I) -> Self {
                iter.fold(Self::zero(), |s, x| s + *x)
            }
        }

        impl<$($g)*> Product for $t {
            fn product<I: Iterator<Item = Self>>(iter: I) -> Self {
                iter.fold(Self::one(), |s, x| s * x)
            }
        }

        impl<'a, $($g)*> Product<&'a $t> for $t {
            fn product<I: Iterator<Item = &'a Self>>(iter: I) -> Self {
                iter.fold(Self::one(), |s, x| s * *x)
            }
        }

        impl<$($g)*> Zero for $t {
            #[inline]
            fn zero() -> Self {
                Self::constant(0.0)
            }
            #[inline]
            fn is_zero(&self) -> bool {
                self.re == 0.0
            }
        }

        impl<$($g)*> One for $t {
            #[inline]
            fn one() -> Self {
                Self::constant(1.0)
            }
        }

        impl<$($g)*> Num for $t {
            type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
            fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
                f64::from_str_radix(s, radix).map(Self::constant)
            }
        }

        impl<$($g)*> Signed for $t {
            #[inline]
            fn abs(&self) -> Self {
                if self.is_positive() {
                    *self
                } else {
                    -*self
                }
            }
            #[inline]
            fn abs_sub(&self, other: &Self) -> Self {
                if self.re > other.re {
                    *self - *other
                } else {
                    Self::zero()
                }
            }
            #[inline]
            fn signum(&self) -> Self {
                Self::constant(if self.re > 0.0 {
                    1.0
                } else if self.re == 0.0 {
                    0.0
                } else {
                    -1.0
                })
            }
            #[inline]
            fn is_positive(&self) -> bool {
                Signed::is_positive(&self.re)
            }
            #[inline]
            fn is_negative(&self) -> bool {
                Signed::is_negative(&self.re)
            }
        }

        impl<$($g)*> FromPrimitive for $t {
            fn from_i64(n: i64) -> Option<Self> {
                f64::from_i64(n).map(Self::constant)
            }
            fn from_u64(n: u64) -> Option<Self> {
                f64::from_u64(n).map(Self::constant)
            }
            fn from_f64(n: f64) -> Option<Self> {
                Some(Self::constant(n))
            }
        }

        impl<$($g)*> From<f64> for $t {
            #[inline]
            fn from(re: f64) -> Self {
                Self::constant(re)
            }
        }

        impl<$($g)*> PartialEq for $t {
            #[inline]
            fn eq(&self, other: &Self) -> bool {
                self.re == other.re
            }
        }

        impl<$($g)*> PartialEq<f64> for $t {
            #[inline]
            fn eq(&self, other: &f64) -> bool {
                self.re == *other
            }
        }

        impl<$($g)*> PartialOrd for $t {
            #[inline]
            fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
                self.re.partial_cmp(&other.re)
            }
        }

        impl<$($g)*> PartialOrd<f64> for $t {
            #[inline]
            fn partial_cmp(&self, other: &f64) -> Option<Ordering> {
                self.re.partial_cmp(other)
            }
        }

        impl<$($g)*> DualStruct for $t {
            type Real = f64;
            type Inner = f64;
            #[inline]
            fn re(&self) -> f64 {
                self.re
            }
            #[inline]
            fn from_inner(inner: &f64) -> Self {
                Self::constant(*inner)
            }
        }

        impl<$($g)*> Mappable<Self> for $t {
            type Output<O> = O;
            #[inline]
            fn map_dual<M: Fn(Self) -> O, O>(self, f: M) -> O {
                f(self)
            }
        }
    };
}

pub(crate) use {assign_op, forward_ref_binop, scalar_traits};
