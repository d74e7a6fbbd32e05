//! Shared helpers of the integration tests: one GPU context per test binary,
//! and the chi-square helpers of `gpu::stats` (re-exported).

#![allow(dead_code)]

use std::sync::OnceLock;

use gpu::GpuContext;

/// The GPU context of this test binary. lavapipe is required in CI, so a
/// missing adapter fails the test (with how to install one) instead of
/// skipping it.
pub fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        let _ = env_logger::builder().is_test(true).try_init();
        match GpuContext::new() {
            Ok(c) => c,
            Err(e) => panic!("GPU tests need an adapter (lavapipe is required in CI; they do not skip): {e}"),
        }
    })
}

// Not every test binary uses every helper.
#[allow(unused_imports)]
pub use gpu::stats::{ChiSquare, bin_cosine, bin_triangle, chi_square, sidak};
