//! Shared helpers of record's CPU tests: a deterministic generator of uniform pairs (rand's
//! PCG64; the tests need reproducible numbers, not the GPU's stream).

#![allow(dead_code)]

use glam::Vec2;
use rand::{Rng as _, SeedableRng};

pub const INV_2_POW_24: f32 = 1.0 / 16_777_216.0;

/// Uniform pairs in [0, 1)^2 from a seed.
pub struct Rng(rand_pcg::Pcg64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(rand_pcg::Pcg64::seed_from_u64(seed))
    }

    pub fn next_2f(&mut self) -> Vec2 {
        Vec2::new(self.0.random(), self.0.random())
    }
}

pub use record::bins::{edge_distance, uniform_sphere as uniform_dir};
