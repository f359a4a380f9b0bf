//! The elementary functions of ergon's second-order scalars (the tape's
//! [`TapeDual`](super::tape), and the dense `SymDual2` of `benches/ad`,
//! which mounts this file): each function is written once as its value φ,
//! its derivative φ' and its second derivative φ'', handed to the scalar's
//! one-argument chain rule.

/// Expands, inside an `impl DualNum for X`, to every one-argument function
/// of `DualNum` written through `self.$unary(φ, φ', φ'') -> Self` (and the
/// spherical Bessel functions through the arithmetic operators).
macro_rules! second_order_functions {
    ($unary:ident) => {
        #[inline]
        fn recip(&self) -> Self {
            let r = self.re.recip();
            self.$unary(r, -r * r, 2.0 * r * r * r)
        }

        #[inline]
        fn powi(&self, n: i32) -> Self {
            match n {
                0 => Self::one(),
                1 => *self,
                2 => *self * *self,
                _ => {
                    let x = self.re;
                    let nf = f64::from(n);
                    let f0 = x.powi(n);
                    let (f1, f2) =
                        $crate::ad::elementary::power_derivatives(x, f0, nf, |m| x.powi(m as i32));
                    self.$unary(f0, f1, f2)
                }
            }
        }

        #[inline]
        fn powf(&self, n: f64) -> Self {
            if n == 0.0 {
                Self::one()
            } else if n == 1.0 {
                *self
            } else if (n - 2.0).abs() < f64::EPSILON {
                *self * *self
            } else {
                let x = self.re;
                let f0 = x.powf(n);
                let (f1, f2) = $crate::ad::elementary::power_derivatives(x, f0, n, |m| x.powf(m));
                self.$unary(f0, f1, f2)
            }
        }

        #[inline]
        fn sqrt(&self) -> Self {
            let r = self.re.recip();
            let f0 = self.re.sqrt();
            let f1 = 0.5 * f0 * r;
            self.$unary(f0, f1, -0.5 * f1 * r)
        }

        #[inline]
        fn cbrt(&self) -> Self {
            let r = self.re.recip();
            let f0 = self.re.cbrt();
            let f1 = f0 * r / 3.0;
            self.$unary(f0, f1, f1 * r * (1.0 / 3.0 - 1.0))
        }

        #[inline]
        fn exp(&self) -> Self {
            let e = self.re.exp();
            self.$unary(e, e, e)
        }

        #[inline]
        fn exp2(&self) -> Self {
            let ln2 = std::f64::consts::LN_2;
            let f0 = self.re.exp2();
            self.$unary(f0, f0 * ln2, f0 * ln2 * ln2)
        }

        #[inline]
        fn exp_m1(&self) -> Self {
            let e = self.re.exp();
            self.$unary(self.re.exp_m1(), e, e)
        }

        #[inline]
        fn ln(&self) -> Self {
            let r = self.re.recip();
            self.$unary(self.re.ln(), r, -r * r)
        }

        #[inline]
        fn log(&self, base: f64) -> Self {
            let r = self.re.recip();
            let f1 = r / base.ln();
            self.$unary(self.re.log(base), f1, -f1 * r)
        }

        #[inline]
        fn log2(&self) -> Self {
            let r = self.re.recip();
            let f1 = r / std::f64::consts::LN_2;
            self.$unary(self.re.log2(), f1, -f1 * r)
        }

        #[inline]
        fn log10(&self) -> Self {
            let r = self.re.recip();
            let f1 = r / std::f64::consts::LN_10;
            self.$unary(self.re.log10(), f1, -f1 * r)
        }

        #[inline]
        fn ln_1p(&self) -> Self {
            let r = (self.re + 1.0).recip();
            self.$unary(self.re.ln_1p(), r, -r * r)
        }

        #[inline]
        fn sin(&self) -> Self {
            let (s, c) = self.re.sin_cos();
            self.$unary(s, c, -s)
        }

        #[inline]
        fn cos(&self) -> Self {
            let (s, c) = self.re.sin_cos();
            self.$unary(c, -s, -c)
        }

        #[inline]
        fn tan(&self) -> Self {
            let t = self.re.tan();
            let d = 1.0 + t * t;
            self.$unary(t, d, 2.0 * t * d)
        }

        #[inline]
        fn sin_cos(&self) -> (Self, Self) {
            let (s, c) = self.re.sin_cos();
            (self.$unary(s, c, -s), self.$unary(c, -s, -c))
        }

        #[inline]
        fn asin(&self) -> Self {
            let x = self.re;
            let r = (1.0 - x * x).recip();
            let f1 = r.sqrt();
            self.$unary(x.asin(), f1, x * f1 * r)
        }

        #[inline]
        fn acos(&self) -> Self {
            let x = self.re;
            let r = (1.0 - x * x).recip();
            let f1 = -r.sqrt();
            self.$unary(x.acos(), f1, x * f1 * r)
        }

        #[inline]
        fn atan(&self) -> Self {
            let x = self.re;
            let r = (1.0 + x * x).recip();
            self.$unary(x.atan(), r, -2.0 * x * r * r)
        }

        #[inline]
        fn sinh(&self) -> Self {
            let (s, c) = (self.re.sinh(), self.re.cosh());
            self.$unary(s, c, s)
        }

        #[inline]
        fn cosh(&self) -> Self {
            let (s, c) = (self.re.sinh(), self.re.cosh());
            self.$unary(c, s, c)
        }

        #[inline]
        fn tanh(&self) -> Self {
            let t = self.re.tanh();
            let d = 1.0 - t * t;
            self.$unary(t, d, -2.0 * t * d)
        }

        #[inline]
        fn asinh(&self) -> Self {
            let x = self.re;
            let r = (1.0 + x * x).recip();
            let f1 = r.sqrt();
            self.$unary(x.asinh(), f1, -x * f1 * r)
        }

        #[inline]
        fn acosh(&self) -> Self {
            let x = self.re;
            let r = (x * x - 1.0).recip();
            let f1 = r.sqrt();
            self.$unary(x.acosh(), f1, -x * f1 * r)
        }

        #[inline]
        fn atanh(&self) -> Self {
            let x = self.re;
            let r = (1.0 - x * x).recip();
            self.$unary(x.atanh(), r, 2.0 * x * r * r)
        }

        fn sph_j0(&self) -> Self {
            if self.re.abs() < f64::EPSILON {
                Self::one() - *self * *self / 6.0
            } else {
                self.sin() / *self
            }
        }

        fn sph_j1(&self) -> Self {
            if self.re.abs() < f64::EPSILON {
                *self / 3.0
            } else {
                let (s, c) = self.sin_cos();
                (s - *self * c) / (*self * *self)
            }
        }

        fn sph_j2(&self) -> Self {
            if self.re.abs() < f64::EPSILON {
                *self * *self / 15.0
            } else {
                let (s, c) = self.sin_cos();
                let s2 = *self * *self;
                ((s - *self * c) * 3.0 - s2 * s) / (s2 * *self)
            }
        }
    };
}

pub(crate) use second_order_functions;

/// φ′(x) and φ″(x) of φ(x) = xⁿ, given f0 = xⁿ: n f0 / x and (n − 1) φ′ / x
/// while f0 and x are normal numbers, otherwise each power on its own
/// (`pow(m)` = xᵐ). The textbook form x^{n−3}·x·x·x (num-dual's) loses every
/// digit of the value and its derivatives once x^{n−3} leaves f64's range,
/// which happens for J^{−2/3} at J ≈ 10⁸⁸ although J^{−2/3} itself is an
/// ordinary number.
#[inline]
pub(crate) fn power_derivatives(x: f64, f0: f64, n: f64, pow: impl Fn(f64) -> f64) -> (f64, f64) {
    if f0.is_normal() && x.is_normal() {
        let f1 = n * f0 / x;
        (f1, (n - 1.0) * f1 / x)
    } else {
        (n * pow(n - 1.0), n * (n - 1.0) * pow(n - 2.0))
    }
}
