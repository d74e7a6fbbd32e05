//! Shared helpers of the tracer's GPU tests (the GPU context and the chi-square helpers are
//! `gpu::testing`'s): the shipped scenes, closed meshes, and running an entry point of `shaders/tests/test_tracer.wgsl`.

#![allow(dead_code)]

pub mod kernel;

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use gpu::testing::{ChiSquare, chi_square_sf, ctx};

use glam::Vec3;
use gpu::wgpu;
use scene::Triangle;
use tracer::gpu_scene::GpuScene;

pub fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// `scenes/{name}.glb`.
pub fn shipped(name: &str) -> scene::Scene {
    let path = scenes_dir().join(format!("{name}.glb"));
    scene::load(&path, &scene::LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub const SHADER: &str = "test_tracer";

/// The compute pipeline of `entry` in `shaders/tests/test_tracer.wgsl`, compiled once per binary.
pub fn pipeline(entry: &str) -> wgpu::ComputePipeline {
    static CACHE: OnceLock<Mutex<HashMap<String, wgpu::ComputePipeline>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(p) = cache.lock().unwrap().get(entry) {
        return p.clone();
    }
    let p = gpu::shader::compute_pipeline(ctx(), SHADER, entry)
        .unwrap_or_else(|e| panic!("{SHADER}::{entry}: {e}"));
    cache.lock().unwrap().insert(entry.to_owned(), p.clone());
    p
}

/// Runs `entry` with `invocations` invocations (workgroups of 64): group 0 is the scene
/// (`scene_bindings` of it; an empty group when `scene` is `None`), group 1 the given
/// `(binding, buffer)` pairs. Blocks until done.
pub fn dispatch(
    entry: &str,
    scene: Option<(&GpuScene, &[u32])>,
    group1: &[(u32, &wgpu::Buffer)],
    invocations: u32,
) {
    let c = ctx();
    let pipeline = pipeline(entry);
    let g0 = match scene {
        Some((s, used)) => s.bind_group(c, &pipeline, used),
        None => c.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("empty scene group"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[],
        }),
    };
    let g1 = gpu::testing::bind_buffers(c, &pipeline, 1, entry, group1);
    let groups = invocations.div_ceil(64);
    // The kernels index by gid.x only: one row of at most 65535 workgroups.
    assert!(groups <= 65535, "{entry}: {invocations} invocations is too many");
    gpu::testing::run_kernel(c, &pipeline, entry, &[&g0, &g1], [groups, 1, 1]);
}

/// Panics unless `failures` is empty, saying how many of `total` checks failed (`what` says
/// which) and listing the first ten: the end of every element-wise GPU/twin comparison here.
pub fn assert_no_failures(failures: &[String], total: usize, what: &str) {
    assert!(
        failures.is_empty(),
        "{} of {total} {what}; first:\n{}",
        failures.len(),
        failures[..failures.len().min(10)].join("\n")
    );
}

/// Difference of two f32 in units in the last place (0 for equal bits, also for +0 / -0;
/// `u32::MAX` when either is NaN or their signs differ away from zero).
pub fn ulps(a: f32, b: f32) -> u32 {
    if a == b {
        return 0;
    }
    if a.is_nan() || b.is_nan() {
        return u32::MAX;
    }
    let key = |x: f32| {
        let b = x.to_bits() as i64;
        if b >> 31 == 1 { -(b & 0x7fff_ffff) } else { b }
    };
    (key(a) - key(b)).unsigned_abs().min(u32::MAX as u64) as u32
}

/// Pearson's statistic for independent binomial cells, each `(successes, trials, p)`:
/// `sum (x - n p)^2 / (n p (1 - p))`, chi-square with one degree of freedom per cell.
/// Every cell must expect at least 5 of each outcome.
pub fn binomial_chi_square(cells: &[(u64, u64, f64)]) -> ChiSquare {
    let mut statistic = 0.0;
    for &(x, n, p) in cells {
        let (n, x) = (n as f64, x as f64);
        assert!(
            n * p >= 5.0 && n * (1.0 - p) >= 5.0,
            "cell with {n} trials and p = {p} expects fewer than 5 of an outcome"
        );
        statistic += (x - n * p).powi(2) / (n * p * (1.0 - p));
    }
    ChiSquare {
        statistic,
        dof: cells.len(),
        p_value: chi_square_sf(cells.len(), statistic),
        cells: cells.len(),
    }
}

/// A triangle with its geometric normal as the shading normals.
pub fn tri(a: Vec3, b: Vec3, c: Vec3, material: u32) -> Triangle {
    let n = (b - a).cross(c - a).normalize_or_zero();
    Triangle { p: [a, b, c], n: [n; 3], material }
}

/// `tris` scaled by `scale` about the origin, then moved by `offset` (materials kept): the
/// packed BVH's box space must follow a scene wherever it sits and whatever its size.
pub fn moved(tris: &[Triangle], offset: Vec3, scale: f32) -> Vec<Triangle> {
    tris.iter()
        .map(|t| tri(t.p[0] * scale + offset, t.p[1] * scale + offset, t.p[2] * scale + offset, t.material))
        .collect()
}

// Closed meshes for watertightness (as in tests/bvh.rs).

/// An icosphere of radius 1 with `levels` subdivisions (the scene crate's generator); shared
/// vertices are bitwise equal.
pub fn icosphere(levels: u32) -> Vec<Triangle> {
    let m = scene::builtin::MeshData::icosphere(levels, |_| 1.0);
    m.indices
        .chunks_exact(3)
        .map(|t| tri(m.positions[t[0] as usize], m.positions[t[1] as usize], m.positions[t[2] as usize], 0))
        .collect()
}

/// The surface of [-1, 1]^3, each face a k x k grid of quads (two triangles each); vertices on
/// shared cube edges are computed by the same formula and so are bitwise equal.
pub fn grid_cube(k: u32) -> Vec<Triangle> {
    let a = |i: u32| -1.0 + 2.0 * i as f32 / k as f32;
    let mut tris = Vec::new();
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let p = |i: u32, j: u32| {
                let mut v = Vec3::ZERO;
                v[axis] = side;
                v[(axis + 1) % 3] = a(i);
                v[(axis + 2) % 3] = a(j);
                v
            };
            for i in 0..k {
                for j in 0..k {
                    let (p00, p10, p01, p11) = (p(i, j), p(i + 1, j), p(i, j + 1), p(i + 1, j + 1));
                    // Alternate the diagonal so that vertices have fans of 4 and 8 triangles.
                    if (i + j) % 2 == 0 {
                        tris.push(tri(p00, p10, p11, 0));
                        tris.push(tri(p00, p11, p01, 0));
                    } else {
                        tris.push(tri(p00, p10, p01, 0));
                        tris.push(tri(p10, p11, p01, 0));
                    }
                }
            }
        }
    }
    tris
}
