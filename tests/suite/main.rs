//! ergon's integration tests: ONE test binary, one module per area of the
//! crate (one link instead of fourteen, which is most of the test build).
//!
//! - everything: `cargo test --test suite`
//! - one area: `cargo test --test suite materials::`
//! - one test: `cargo test --test suite -- --exact stencils::distance::derivatives_invariance_and_rest_state`
//!
//! tests/allocation.rs stays a binary of its own: it installs a counting
//! global allocator, which must see no other test's allocations.
//!
//! # Adding tests
//!
//! Tests of an existing area go in its module. For a new area (say the
//! contact stage, src/contact/), create `tests/suite/contact.rs` and add
//! `mod contact;` to the list below (sorted). Helpers shared by several
//! modules go in tests/common/ (`crate::common::…`). Make a new binary
//! (`tests/<name>.rs`) only for a test that needs a process of its own, as
//! the allocator test does.

#[path = "../common/mod.rs"]
mod common;

/// `crate::prelude` for the energy files that `public_api` mounts as they
/// are (they say `use crate::prelude::*;`): ergon's public prelude, nothing
/// more.
mod prelude {
    pub use ergon::prelude::*;
}

mod adversarial;
mod anisotropic;
mod assembly;
mod check;
mod contact;
mod elements;
mod fused;
mod implicit_euler;
mod integrators;
mod isotropic;
mod layers;
mod materials;
mod mesh_io;
mod newton;
mod projection;
mod public_api;
mod quasi_static;
mod report_gaps;
mod stencils;
mod stretch;
mod vbd;
