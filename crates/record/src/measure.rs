//! Measuring how well a guide fits the light: the variance factor of
//! importance sampling `f = L cos+` with a guide (mixed with cosine BSDF
//! sampling), by quadrature over the sphere. Used to choose the quantisation
//! curve (see [`crate::quantize`] and `examples/curves.rs`); the lead can call
//! it with real records and radiance fields later.
//!
//! `variance_factor = (int f^2 / p) / (int f)^2`: the variance of the
//! one-sample estimator `f / p` divided by the squared integral, plus 1. It is
//! 1 for sampling exactly proportional to `f`, infinite when `p = 0` somewhere
//! `f > 0`.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::bins::{BIN_COUNT, dir_to_bin};
use crate::sample::{Guide, effective_alpha};

/// Point `i` of the `n`-point spherical Fibonacci lattice, in f64 and of unit length (to
/// rounding): `y = 1 - (2 i + 1) / n` (so the set is stratified in `y = cos(theta)` about the
/// record's pole +y), azimuth `i` times the golden angle. The one construction of the set:
/// [`SphereQuadrature::fibonacci`] and the guide's cone table (`guide::cone::cone_table`)
/// both use it.
pub fn fibonacci_point(i: usize, n: usize) -> DVec3 {
    let golden = PI * (3.0 - 5f64.sqrt());
    let y = 1.0 - (2 * i + 1) as f64 / n as f64;
    let r = (1.0 - y * y).max(0.0).sqrt();
    let t = golden * i as f64;
    DVec3::new(r * t.cos(), y, r * t.sin())
}

/// Equal-weight quadrature points on the sphere (spherical Fibonacci
/// lattice) with their bins.
#[derive(Clone, Debug)]
pub struct SphereQuadrature {
    pub dirs: Vec<Vec3>,
    pub bins: Vec<u32>,
}

impl SphereQuadrature {
    /// `n` points of the spherical Fibonacci lattice (each of weight `4 pi / n`): the
    /// [`fibonacci_point`]s rounded to f32.
    pub fn fibonacci(n: usize) -> Self {
        let dirs: Vec<Vec3> = (0..n).map(|i| fibonacci_point(i, n).as_vec3()).collect();
        let bins = dirs.iter().map(|&d| dir_to_bin(d)).collect();
        Self { dirs, bins }
    }

    /// Quadrature weight of each point.
    pub fn weight(&self) -> f64 {
        4.0 * PI / self.dirs.len() as f64
    }

    /// `radiance` at every point.
    pub fn eval(&self, radiance: impl Fn(Vec3) -> f64) -> Vec<f64> {
        self.dirs.iter().map(|&d| radiance(d)).collect()
    }

    /// Mean of `values` over each bin: what an ideal cone tracer would store.
    pub fn bin_means(&self, values: &[f64]) -> [f32; BIN_COUNT as usize] {
        let mut sum = [0.0f64; BIN_COUNT as usize];
        let mut count = [0u64; BIN_COUNT as usize];
        for (&b, &v) in self.bins.iter().zip(values) {
            sum[b as usize] += v;
            count[b as usize] += 1;
        }
        std::array::from_fn(|b| if count[b] == 0 { 0.0 } else { (sum[b] / count[b] as f64) as f32 })
    }

    /// Variance factor of sampling `f = values * cos+(n)` with the mixture
    /// `alpha * guide + (1 - alpha) * cos+ / pi` (alpha forced to 0 when the
    /// guide is empty; `guide = None` is cosine sampling alone). NaN when
    /// `int f = 0`.
    pub fn variance_factor(&self, values: &[f64], normal: Vec3, alpha: f32, guide: Option<&Guide>) -> f64 {
        let alpha = guide.map_or(0.0, |g| effective_alpha(alpha, g)) as f64;
        let (mut i1, mut i2) = (0.0f64, 0.0f64);
        for ((&d, &b), &l) in self.dirs.iter().zip(&self.bins).zip(values) {
            let cos = d.dot(normal).max(0.0) as f64;
            let f = l * cos;
            if f == 0.0 {
                continue;
            }
            let pg = guide.map_or(0.0, |g| g.pdf_in_bin(b) as f64);
            let p = alpha * pg + (1.0 - alpha) * cos / PI;
            i1 += f;
            i2 += if p > 0.0 { f * f / p } else { f64::INFINITY };
        }
        let w = self.weight();
        (i2 * w) / (i1 * w).powi(2)
    }
}

/// A synthetic radiance field: name and `L(dir)`.
pub type Field = (&'static str, Box<dyn Fn(Vec3) -> f64 + Send + Sync>);

/// The fields of the curve measurement: a small bright source with ambient
/// light, a lamp, two peaks, uniform light, a sky gradient, a field with a
/// 10^6 dynamic range, and a lamp plus a wide lit wall.
pub fn synthetic_fields() -> Vec<Field> {
    let mu1 = DVec3::new(0.3, 0.8, 0.5).normalize();
    let mu2 = DVec3::new(-0.6, 0.5, -0.2).normalize();
    let mu3 = DVec3::new(0.7, -0.2, 0.1).normalize();
    let cone = move |d: Vec3, mu: DVec3, deg: f64| {
        if d.as_dvec3().dot(mu) >= deg.to_radians().cos() { 1.0 } else { 0.0 }
    };
    vec![
        ("sun 3deg + ambient", Box::new(move |d| 1.0 + 1000.0 * cone(d, mu1, 3.0))),
        ("lamp 10deg + ambient", Box::new(move |d| 1.0 + 50.0 * cone(d, mu1, 10.0))),
        ("two peaks", Box::new(move |d| 0.5 + 100.0 * cone(d, mu1, 8.0) + 30.0 * cone(d, mu2, 8.0))),
        ("uniform", Box::new(|_| 1.0)),
        ("sky gradient", Box::new(|d| 0.05 + (d.y.max(0.0) as f64).powi(2))),
        ("hdr (1e6 : 1)", Box::new(move |d| 0.01 + 1e4 * cone(d, mu1, 2.0) + 10.0 * cone(d, mu3, 20.0))),
        ("lamp + lit wall", Box::new(move |d| 0.2 + 50.0 * cone(d, mu1, 10.0) + 3.0 * cone(d, mu2, 40.0))),
    ]
}

/// The shading normals the measurement averages over: the axes the scenes
/// use most and some oblique ones.
pub fn measurement_normals() -> Vec<Vec3> {
    [
        Vec3::Y,
        Vec3::X,
        -Vec3::Z,
        Vec3::new(1.0, 0.3, -0.7),
        Vec3::new(-0.2, 0.9, 0.4),
        Vec3::new(0.5, -0.5, 0.7),
        Vec3::new(0.1, 0.2, 1.0),
        -Vec3::Y,
    ]
    .iter()
    .map(|n| n.normalize())
    .collect()
}

/// Mean variance factor over `normals` of the guide built from `weights`
/// (`None`: cosine sampling alone).
pub fn mean_variance_factor(
    q: &SphereQuadrature,
    values: &[f64],
    weights: Option<&[f32; BIN_COUNT as usize]>,
    normals: &[Vec3],
    alpha: f32,
) -> f64 {
    normals
        .iter()
        .map(|&n| {
            let g = weights.map(|w| Guide::from_weights(w, n));
            q.variance_factor(values, n, alpha, g.as_ref())
        })
        .sum::<f64>()
        / normals.len() as f64
}
