//! Rust twins of `shaders/constants.wgsl`, `shaders/rng.wgsl` and
//! `shaders/sampling.wgsl`: the same operations in the same order, so the
//! integer hash matches the GPU bit for bit and the floats up to the GPU's
//! trig / sqrt precision (tested in `tests/gpu_sampling.rs`). The CPU side of
//! the GPU tests uses these: the twins' own tests and those of the tracer's
//! kernels, the guide passes and `record.wgsl` (record's own CPU tests draw from
//! rand's PCG64 instead, since record sits below gpu).

use glam::{Mat3, Vec2, Vec3};

pub const PI: f32 = std::f32::consts::PI;
pub const TWO_PI: f32 = std::f32::consts::TAU;
pub const FOUR_PI: f32 = 4.0 * std::f32::consts::PI;
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
pub const INV_TWO_PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
pub const INV_FOUR_PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;
pub const PI_OVER_2: f32 = std::f32::consts::FRAC_PI_2;
pub const PI_OVER_4: f32 = std::f32::consts::FRAC_PI_4;
pub const F32_MAX: f32 = f32::MAX;
pub const INV_2_POW_24: f32 = 1.0 / 16_777_216.0;

/// Every constant above by its name in `shaders/constants.wgsl`: the list the twin checks
/// compare through naga.
pub const WGSL_CONSTANTS: [(&str, f32); 10] = [
    ("PI", PI),
    ("TWO_PI", TWO_PI),
    ("FOUR_PI", FOUR_PI),
    ("INV_PI", INV_PI),
    ("INV_TWO_PI", INV_TWO_PI),
    ("INV_FOUR_PI", INV_FOUR_PI),
    ("PI_OVER_2", PI_OVER_2),
    ("PI_OVER_4", PI_OVER_4),
    ("F32_MAX", F32_MAX),
    ("INV_2_POW_24", INV_2_POW_24),
];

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
        unit_f32(self.next_u32())
    }

    pub fn next_2f(&mut self) -> Vec2 {
        let x = self.next_f32();
        let y = self.next_f32();
        Vec2::new(x, y)
    }
}

/// The block index of a pixel's seed key (`rng.wgsl`'s `PIXEL_SEED_BLOCK`): above any
/// `counter / 4` of an [`Rng`], so the key never equals one of its blocks.
pub const PIXEL_SEED_BLOCK: u32 = 0x9e37_79b9;

/// Sobol's second dimension of point `n` (`sobol_second` in `rng.wgsl`).
pub fn sobol_second(n: u32) -> u32 {
    let (mut v, mut x, mut i) = (1u32 << 31, 0u32, n);
    while i != 0 {
        if i & 1 != 0 {
            x ^= v;
        }
        v ^= v >> 1;
        i >>= 1;
    }
    x
}

/// Burley's hash-based nested uniform scramble of `x` (`owen_scramble` in `rng.wgsl`).
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits().wrapping_add(seed);
    for m in [0x6c50_b47c_u32, 0xb82f_1e52, 0xc7af_e638, 0x8d22_f6e6] {
        v ^= v.wrapping_mul(m);
    }
    v.reverse_bits()
}

/// Where in its pixel frame `frame`'s sample goes under the stratified pixel sampler: point
/// `frame / 2` of the Owen-scrambled Sobol (0, 2)-sequence of the pixel's stream `frame % 2`
/// (its even or its odd frames). Twin of `pixel_jitter` in `rng.wgsl`, which says why.
pub fn pixel_jitter(pixel: u32, frame: u32, seed: u32) -> Vec2 {
    let stream = frame & 1;
    let h = pcg4d([pixel, u32::MAX - stream, seed, PIXEL_SEED_BLOCK]);
    let n = frame >> 1;
    let p = [owen_scramble(n.reverse_bits(), h[0]), owen_scramble(sobol_second(n), h[1])];
    Vec2::new(unit_f32(p[0]), unit_f32(p[1]))
}

/// A u32 as a float in [0, 1): its top 24 bits, so the value is exact in f32 and never 1 (the
/// WGSL side's `rand_f32` and `pixel_jitter` do the same).
fn unit_f32(x: u32) -> f32 {
    (x >> 8) as f32 * INV_2_POW_24
}

/// Shirley-Chiu concentric square-to-disk map.
pub fn sample_disk_concentric(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, PI_OVER_4 * (o.y / o.x))
    } else {
        (o.y, PI_OVER_2 - PI_OVER_4 * (o.x / o.y))
    };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Cosine-weighted direction on the z-up hemisphere (Malley); pdf
/// `cos(theta) / pi`.
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let o = 2.0 * u - Vec2::ONE;
    let r = o.x.abs().max(o.y.abs());
    let d = sample_disk_concentric(u);
    let z = ((1.0 - r) * (1.0 + r)).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * INV_PI
}

/// Orthonormal basis (tangent, bitangent, n) as matrix columns, Duff et al.
/// 2017. `n.z >= 0.0` picks the sign, as in WGSL (so -0.0 counts as +).
pub fn onb(n: Vec3) -> Mat3 {
    let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = Vec3::new(b, s + n.y * n.y * a, -n.y);
    Mat3::from_cols(t, bt, n)
}

/// Uniform barycentrics (b0, b1, b2) on a triangle, square-root
/// parametrisation; pdf `1 / area`.
pub fn sample_triangle(u: Vec2) -> Vec3 {
    let su0 = u.x.sqrt();
    let b0 = 1.0 - su0;
    let b1 = u.y * su0;
    Vec3::new(b0, b1, 1.0 - b0 - b1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg4d_known_value_and_bijective_on_a_sample() {
        // Hand-computed: key 0 -> every lane 1013904223 before the first mix.
        let c: u32 = 1_013_904_223;
        let mut v = [c; 4];
        for round in 0..2 {
            v[0] = v[0].wrapping_add(v[1].wrapping_mul(v[3]));
            v[1] = v[1].wrapping_add(v[2].wrapping_mul(v[0]));
            v[2] = v[2].wrapping_add(v[0].wrapping_mul(v[1]));
            v[3] = v[3].wrapping_add(v[1].wrapping_mul(v[2]));
            if round == 0 {
                v = v.map(|x| x ^ (x >> 16));
            }
        }
        assert_eq!(pcg4d([0; 4]), v);
        let mut seen = std::collections::HashSet::new();
        for k in 0..1u32 << 16 {
            assert!(seen.insert(pcg4d([k & 255, k >> 8, 0, k % 3])));
        }
    }

    #[test]
    fn rand_f32_range() {
        let mut rng = Rng::new(7, 3, 42);
        for _ in 0..100_000 {
            let x = rng.next_f32();
            assert!((0.0..1.0).contains(&x));
        }
        assert_eq!(((u32::MAX >> 8) as f32) * INV_2_POW_24, 1.0 - INV_2_POW_24);
    }

    #[test]
    fn cosine_hemisphere_is_unit_and_upper() {
        let mut rng = Rng::new(0, 0, 1);
        for _ in 0..10_000 {
            let d = cosine_hemisphere(rng.next_2f());
            assert!(d.z >= 0.0);
            assert!((d.length() - 1.0).abs() < 1e-5, "{d}");
        }
        assert_eq!(cosine_hemisphere(Vec2::splat(0.5)), Vec3::Z);
    }

    #[test]
    fn onb_is_orthonormal_right_handed() {
        let mut rng = Rng::new(1, 2, 3);
        let mut normals = vec![Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(1.0, 0.0, -0.0)];
        for _ in 0..1000 {
            let u = rng.next_2f();
            let z = 1.0 - 2.0 * u.x;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = TWO_PI * u.y;
            normals.push(Vec3::new(r * phi.cos(), r * phi.sin(), z).normalize());
        }
        normals.push(Vec3::new(1e-4, 0.0, -1.0).normalize());
        for n in normals {
            let m = onb(n);
            let (t, b) = (m.x_axis, m.y_axis);
            assert!((t.length() - 1.0).abs() < 1e-5 && (b.length() - 1.0).abs() < 1e-5);
            assert!(t.dot(b).abs() < 1e-5 && t.dot(n).abs() < 1e-5 && b.dot(n).abs() < 1e-5);
            assert!((t.cross(b) - n).length() < 1e-5, "not right-handed for {n}");
        }
    }

    #[test]
    fn triangle_barycentrics_sum_to_one() {
        let mut rng = Rng::new(5, 0, 0);
        for _ in 0..10_000 {
            let b = sample_triangle(rng.next_2f());
            assert!(b.min_element() >= 0.0, "{b}");
            assert!((b.x + b.y + b.z - 1.0).abs() < 1e-6);
        }
    }
}
