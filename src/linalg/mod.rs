//! Linear algebra for the solvers: PSD projection of element Hessians and the sparse linear
//! solvers.

pub mod block_csc;
pub mod block_jacobi;
pub mod linear_solver;
pub mod projection;
