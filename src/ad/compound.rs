//! Closed-form primitives of the second-order tape: det F, ‖A‖²_F and the
//! fiber invariant I₄ = ‖Fa‖², each recorded as ONE node
//! ([`super::tape::compound`]) with its gradient and its [`Kind`], which
//! gives the second derivatives, instead of the dozen or more nodes of its
//! arithmetic.
//!
//! [`crate::math::det`], [`crate::math::norm_squared`] (hence
//! `first_invariant`, `ln_det`, `third_invariant`) and
//! [`crate::math::fourth_invariant`] compute the value and gradient from
//! the real parts (as they do for first-order duals) and hand them to
//! [`closed_form`]. It answers only for the tape's own number, whose
//! arguments are the pass's variables or their scalings, and the helpers
//! call it only where the plain formulas are finite; every other scalar,
//! and the tape in any other case, takes the plain arithmetic. The
//! derivatives are the same either way, to rounding (the arithmetic's
//! adjoints sum the same products in another order).

use super::tape::{MAX_ARGS, TapeDual, compound};
use crate::scalar::Real;
use nalgebra::SMatrix;
use std::any::{Any, TypeId};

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

/// `T` is the tape's scalar (a check the compiler folds to a constant).
#[inline(always)]
pub(crate) fn on_tape<T: Real>() -> bool {
    TypeId::of::<T>() == TypeId::of::<TapeDual>()
}

/// y = φ(x) of kind `kind` as one tape node, from the value `y` and the
/// gradient `g` (∂φ/∂xᵢ) its caller computed in closed form. `None` unless
/// `T` is the tape's scalar and x's entries have one-variable gradients;
/// the caller then computes φ with plain arithmetic.
#[inline]
pub(crate) fn closed_form<T: Real, const R: usize, const C: usize>(
    kind: Kind,
    x: &SMatrix<T, R, C>,
    y: f64,
    g: &SMatrix<f64, R, C>,
) -> Option<T> {
    let x = (x as &dyn Any).downcast_ref::<SMatrix<TapeDual, R, C>>()?;
    let y = compound(kind, x.as_slice(), y, g.as_slice())?;
    (&y as &dyn Any).downcast_ref::<T>().copied()
}
