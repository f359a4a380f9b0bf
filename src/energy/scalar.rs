//! The scalar bound every energy is written against.

use num_dual::DualNum;

/// A real number that carries derivatives: `f64` itself, or any num-dual
/// number whose primitive is `f64` (`Dual64`, `DualSVec64<N>`, `Dual2SVec64<N>`,
/// `HyperDual64`, nested duals, ...).
///
/// Write energies generic over `T: Real`; the framework instantiates them with
/// the dual type it needs to obtain gradients and Hessians. Constants enter as
/// `T::from(2.0)` or on the right of an operator (`x * 2.0`, `x - 1.0`).
/// Comparisons (`x < 0.0`) look at the real part only, so branching on the
/// state is safe.
pub trait Real: DualNum<Primitive = f64> + Copy + Send + Sync + 'static {}

impl<T: DualNum<Primitive = f64> + Copy + Send + Sync + 'static> Real for T {}
