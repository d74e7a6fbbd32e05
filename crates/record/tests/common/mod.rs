//! Shared helpers of record's CPU tests: bin-edge distance, uniform sphere directions, and a
//! small deterministic generator (the same PCG4D stream as `gpu::sampling::Rng`, copied here
//! so that record's tests need no crate above record).

#![allow(dead_code)]

use std::f64::consts::{PI, TAU};

use glam::{Vec2, Vec3};

pub const INV_2_POW_24: f32 = 1.0 / 16_777_216.0;

/// 4D PCG hash (Jarzynski & Olano 2020): a bijection on 128 bits, so distinct keys give
/// distinct blocks. Twin of `pcg4d` in `rng.wgsl`.
pub fn pcg4d(key: [u32; 4]) -> [u32; 4] {
    let mut v = key.map(|k| k.wrapping_mul(1_664_525).wrapping_add(1_013_904_223));
    let mix = |v: &mut [u32; 4]| {
        v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
        v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
        v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
        v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
    };
    mix(&mut v);
    v = v.map(|x| x ^ (x >> 16));
    mix(&mut v);
    v
}

/// The WGSL per-invocation generator (`rng_init`, `rand_u32`, `rand_f32`): number `n` of the
/// stream of (pixel, frame, seed) is lane `n % 4` of `pcg4d([pixel, frame, seed, n / 4])`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rng {
    key: [u32; 3],
    counter: u32,
    block: [u32; 4],
}

impl Rng {
    pub fn new(pixel: u32, frame: u32, seed: u32) -> Self {
        Self { key: [pixel, frame, seed], counter: 0, block: [0; 4] }
    }

    pub fn next_u32(&mut self) -> u32 {
        let lane = (self.counter & 3) as usize;
        if lane == 0 {
            let [p, f, s] = self.key;
            self.block = pcg4d([p, f, s, self.counter >> 2]);
        }
        self.counter = self.counter.wrapping_add(1);
        self.block[lane]
    }

    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * INV_2_POW_24
    }

    pub fn next_2f(&mut self) -> Vec2 {
        let x = self.next_f32();
        let y = self.next_f32();
        Vec2::new(x, y)
    }
}

/// Angular distance (radians, f64) from `d` to the nearest bin edge (polar
/// cone or azimuth half-plane); small values mark directions whose bin may
/// legitimately differ between CPU and GPU rounding. `d` is a world direction.
pub fn edge_distance(d: Vec3) -> f64 {
    let d = record::bins::to_record_frame(d).as_dvec3().normalize();
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let mut best = f64::INFINITY;
    for k in 0..=8 {
        let edge = (1.0 - k as f64 / 4.0).acos();
        best = best.min((theta - edge).abs());
    }
    let s = (d.x * d.x + d.z * d.z).sqrt();
    if s > 0.0 {
        let mut phi = d.z.atan2(d.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let step = PI / 8.0;
        let off = phi - (phi / step).round() * step;
        // Distance on the sphere to the half-plane is about s * |offset|.
        best = best.min(s * off.abs());
    }
    best
}

/// Uniform direction on the sphere from two uniforms.
pub fn uniform_dir(u: glam::Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f32::consts::TAU * u.y;
    Vec3::new(r * phi.cos(), z, r * phi.sin())
}
