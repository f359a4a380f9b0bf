//! Closed-form primitives of the second-order tape: det F, ‖A‖²_F and the
//! fiber invariant I₄ = ‖Fa‖², each recorded as ONE node ([`super::tape::compound`]) with its gradient and
//! its [`Kind`], which gives the second derivatives, instead of the 14
//! (det) or 17 (‖F‖²) nodes of its arithmetic.
//!
//! [`crate::math::det`], [`crate::math::norm_squared`] (hence
//! `first_invariant`, `ln_det`, `third_invariant`) and
//! [`crate::math::fourth_invariant`] try these first for a second-order
//! scalar. They answer only for the tape's own number, whose
//! arguments are the pass's variables or their scalings, and only where the
//! plain formulas are finite; every other scalar, and the tape in any other
//! case, takes the plain arithmetic. The derivatives are the same either
//! way, to rounding (the arithmetic's adjoints sum the same products in
//! another order).

use super::tape::{MAX_ARGS, TapeDual, compound};
use crate::math::{all_finite, cofactor};
use crate::scalar::Real;
use nalgebra::SMatrix;
use num_dual::DualStruct;
use std::any::Any;

/// What a compound node computes, and so its second derivatives.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Kind {
    /// det of a 2 × 2 matrix (column-major entries).
    Det2,
    /// det of a 3 × 3 matrix (column-major entries).
    Det3,
    /// The sum of the squares of n entries.
    SumOfSquares(u8),
    /// ‖F a‖² of a D × D matrix (column-major entries) and a fixed a:
    /// ∂²/∂F_ij∂F_kl = 2 δ_ik a_j a_l.
    FiberStretch { dim: u8, a: [f64; 3] },
}

/// The nonzero second derivatives of det F, 3 × 3, one per unordered pair
/// of entries: ∂²J/∂F_ia∂F_kb = ε_ikm ε_abc F_mc (i < k, a ≠ b), as (index
/// of F_ia, index of F_kb, index of F_mc, sign), column-major (F_ia is entry
/// i + 3a).
const DET3: [(usize, usize, usize, f64); 18] = {
    let mut t = [(0, 0, 0, 0.0); 18];
    let rows = [(0, 1, 2, 1.0), (0, 2, 1, -1.0), (1, 2, 0, 1.0)];
    let mut n = 0;
    let mut r = 0;
    while r < 3 {
        let (i, k, m, eik) = rows[r];
        let mut a = 0;
        while a < 3 {
            let mut b = 0;
            while b < 3 {
                if b != a {
                    let c = 3 - a - b;
                    // ε_abc = +1 for the cyclic orders (b = a + 1 mod 3).
                    let eab = if (b + 3 - a) % 3 == 1 { 1.0 } else { -1.0 };
                    t[n] = (i + 3 * a, k + 3 * b, m + 3 * c, eik * eab);
                    n += 1;
                }
                b += 1;
            }
            a += 1;
        }
        r += 1;
    }
    t
};

impl Kind {
    /// Calls `add(p, q, ∂²φ/∂x_p∂x_q)` for each nonzero second derivative
    /// at the arguments' values `x`, once per unordered pair {p, q}.
    #[inline(always)]
    pub(crate) fn second_derivatives(
        self,
        x: &[f64; MAX_ARGS],
        mut add: impl FnMut(usize, usize, f64),
    ) {
        match self {
            Kind::Det2 => {
                add(0, 3, 1.0);
                add(1, 2, -1.0);
            }
            Kind::Det3 => {
                for &(p, q, m, sign) in &DET3 {
                    add(p, q, sign * x[m]);
                }
            }
            Kind::SumOfSquares(n) => {
                for p in 0..n as usize {
                    add(p, p, 2.0);
                }
            }
            Kind::FiberStretch { dim, a } => {
                let d = dim as usize;
                for i in 0..d {
                    for j in 0..d {
                        for l in j..d {
                            add(i + d * j, i + d * l, 2.0 * a[j] * a[l]);
                        }
                    }
                }
            }
        }
    }
}

/// `m` as a matrix of tape numbers, when `T` is the tape's scalar.
#[inline(always)]
fn on_tape<T: Real, const R: usize, const C: usize>(
    m: &SMatrix<T, R, C>,
) -> Option<&SMatrix<TapeDual, R, C>> {
    (m as &dyn Any).downcast_ref()
}

/// A tape number as `T` (which is the tape's scalar: see [`on_tape`]).
#[inline(always)]
fn from_tape<T: Real>(y: TapeDual) -> Option<T> {
    (&y as &dyn Any).downcast_ref().copied()
}

/// det F as one tape node with gradient cof F. `None` unless `T` is the
/// tape's scalar, F's entries have one-variable gradients, and F, cof F and
/// J are finite.
#[inline]
pub(crate) fn det<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> Option<T> {
    let f = on_tape(f)?;
    let re = f.map(|v| v.re());
    let cof = cofactor(&re);
    let j = crate::math::det(&re);
    if !(all_finite(re.as_slice()) && all_finite(cof.as_slice()) && j.is_finite()) {
        return None;
    }
    let kind = if D == 2 { Kind::Det2 } else { Kind::Det3 };
    from_tape(compound(kind, f.as_slice(), j, cof.as_slice())?)
}

/// ‖A‖²_F as one tape node with gradient 2A. `None` unless `T` is the
/// tape's scalar, A's entries have one-variable gradients, and ‖A‖² is
/// finite.
#[inline]
pub(crate) fn norm_squared<T: Real, const D: usize>(a: &SMatrix<T, D, D>) -> Option<T> {
    let a = on_tape(a)?;
    let re = a.map(|v| v.re());
    let y = crate::math::ddot(&re, &re);
    if !y.is_finite() {
        return None;
    }
    let g = re * 2.0;
    from_tape(compound(
        Kind::SumOfSquares((D * D) as u8),
        a.as_slice(),
        y,
        g.as_slice(),
    )?)
}

/// I₄ = ‖F a‖² as one tape node with gradient 2 (F a) aᵀ (`a` holds the
/// first D entries of the fiber direction). `None` unless `T` is the tape's
/// scalar, F's entries have one-variable gradients, and I₄ is finite.
#[inline]
pub(crate) fn fourth_invariant<T: Real, const D: usize>(
    f: &SMatrix<T, D, D>,
    a: &[f64; 3],
) -> Option<T> {
    let f = on_tape(f)?;
    let re = f.map(|v| v.re());
    let y = crate::math::fourth_invariant(&re, &nalgebra::Vector3::from(*a));
    if !y.is_finite() {
        return None;
    }
    let fa: [f64; D] = std::array::from_fn(|i| (0..D).fold(0.0, |s, k| s + re[(i, k)] * a[k]));
    let g = SMatrix::<f64, D, D>::from_fn(|i, j| 2.0 * fa[i] * a[j]);
    let kind = Kind::FiberStretch {
        dim: D as u8,
        a: *a,
    };
    from_tape(compound(kind, f.as_slice(), y, g.as_slice())?)
}
