//! The whole kernel on lavapipe: white furnace (with a glass sphere that must vanish), an
//! analytic direct-lighting set-up, determinism, and hard cases that must give no NaN/Inf.
//! Every bound is statistical, from the samples' own variance.

use glam::Vec3;
// The renders are serialised with `lock`: lavapipe runs one kernel at a time well.
use gpu::testing::{ctx, lock};
use scene::{Camera, Material, MaterialKind, Scene, Settings, Triangle};
use tracer::{Accumulation, RenderSettings, Renderer};

fn material(name: &str, kind: MaterialKind, albedo: f32, emission: f32, ior: f32) -> Material {
    Material {
        name: name.into(),
        kind,
        albedo: Vec3::splat(albedo),
        emission: Vec3::splat(emission),
        two_sided_emission: false,
        ior,
    }
}

/// Two triangles over `o + s u + t v`, facing `u x v`, with flat normals.
fn quad(o: Vec3, u: Vec3, v: Vec3, m: u32, out: &mut Vec<Triangle>) {
    let n = u.cross(v).normalize();
    for p in [[o, o + u, o + u + v], [o, o + u + v, o + v]] {
        out.push(Triangle { p, n: [n; 3], material: m });
    }
}

/// A cube of side 2s centred at c, faces pointing inward (`inward`) or outward.
fn cube(c: Vec3, s: f32, inward: bool, m: u32, out: &mut Vec<Triangle>) {
    let (x, y, z) = (Vec3::X * 2.0 * s, Vec3::Y * 2.0 * s, Vec3::Z * 2.0 * s);
    let lo = c - Vec3::splat(s);
    let faces = [(lo, z, y), (lo + x, y, z), (lo, x, z), (lo + y, z, x), (lo, y, x), (lo + z, x, y)];
    for (o, u, v) in faces {
        // Outward winding is (o, u, v) for the -axis faces as listed; flip for inward.
        if inward { quad(o, v, u, m, out) } else { quad(o, u, v, m, out) }
    }
}

/// A flat-faceted sphere (geometric normals), outward.
fn sphere(c: Vec3, r: f32, m: u32, out: &mut Vec<Triangle>) {
    let (seg, rings) = (24, 12);
    let p = |i: u32, j: u32| {
        let th = std::f32::consts::PI * j as f32 / rings as f32;
        let ph = std::f32::consts::TAU * i as f32 / seg as f32;
        c + r * Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin())
    };
    for j in 0..rings {
        for i in 0..seg {
            let (a, b, cc, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            for t in [[a, d, b], [b, d, cc]] {
                let n = (t[1] - t[0]).cross(t[2] - t[0]);
                if n.length() > 1e-9 {
                    out.push(Triangle { p: t, n: [n.normalize(); 3], material: m });
                }
            }
        }
    }
}

fn render(scene: &Scene, settings: RenderSettings, spp: u32) -> Accumulation {
    let _g = lock();
    let mut r = Renderer::new(ctx(), scene, settings).expect("renderer");
    for _ in 0..spp {
        let f = r.render_frame().expect("frame");
        assert_eq!(f.nonfinite, 0, "the kernel counted NaN/Inf samples");
    }
    let acc = r.accumulation().expect("readback");
    for (i, (s, q)) in acc.sum.iter().zip(&acc.sum_sq).enumerate() {
        assert!(s.iter().chain(q).all(|x| x.is_finite()), "pixel {i} is not finite: {s:?} {q:?}");
    }
    acc
}

/// z-scores of the image-wide mean against `expected[pixel]`, per channel.
fn z_scores(acc: &Accumulation, expected: &[f32]) -> [f64; 3] {
    let (mean, var) = (acc.mean(), acc.variance());
    let n = acc.frames as f64;
    let p = mean.len() as f64;
    std::array::from_fn(|c| {
        let m: f64 = mean.iter().zip(expected).map(|(x, e)| (x[c] - e) as f64).sum::<f64>() / p;
        let se = (var.iter().map(|v| v[c] as f64 / n).sum::<f64>()).sqrt() / p;
        m / se
    })
}

/// Normal quantile bound for `tests` two-sided tests at family-wise level 0.01 (Šidák).
fn z_bound(tests: usize) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    let a = 1.0 - 0.99f64.powf(1.0 / tests as f64);
    Normal::standard().inverse_cdf(1.0 - a / 2.0)
}

/// Per-tile z-scores too, so a local error cannot hide in the image-wide mean.
fn assert_matches(acc: &Accumulation, expected: &[f32], tile: u32, what: &str) {
    let tiles_x = acc.width.div_ceil(tile);
    let tiles = (tiles_x * acc.height.div_ceil(tile)) as usize;
    let bound = z_bound(3 * (tiles + 1));
    let z = z_scores(acc, expected);
    assert!(z.iter().all(|z| z.abs() < bound), "{what}: image mean off by z = {z:?} (bound {bound:.2})");
    for t in 0..tiles as u32 {
        let (tx, ty) = (t % tiles_x, t / tiles_x);
        let idx: Vec<usize> = (0..acc.height)
            .flat_map(|y| (0..acc.width).map(move |x| (x, y)))
            .filter(|(x, y)| x / tile == tx && y / tile == ty)
            .map(|(x, y)| (y * acc.width + x) as usize)
            .collect();
        let sub = Accumulation {
            width: idx.len() as u32,
            height: 1,
            frames: acc.frames,
            sum: idx.iter().map(|&i| acc.sum[i]).collect(),
            sum_sq: idx.iter().map(|&i| acc.sum_sq[i]).collect(),
            odd_sum: idx.iter().map(|&i| acc.odd_sum[i]).collect(),
            odd_frames: acc.odd_frames,
        };
        let e: Vec<f32> = idx.iter().map(|&i| expected[i]).collect();
        let z = z_scores(&sub, &e);
        assert!(
            z.iter().all(|z| z.abs() < bound),
            "{what}: tile ({tx}, {ty}) off by z = {z:?} (bound {bound:.2})"
        );
    }
}

fn settings(w: u32, h: u32, depth: u32) -> RenderSettings {
    RenderSettings::new(w, h, depth)
}

fn furnace_scene(glass: bool) -> Scene {
    let mats = vec![
        material("wall", MaterialKind::Diffuse, 0.5, 1.0, 1.0),
        material("glass", MaterialKind::Dielectric, 1.0, 0.0, 1.5),
    ];
    let mut t = Vec::new();
    cube(Vec3::ZERO, 1.0, true, 0, &mut t);
    if glass {
        sphere(Vec3::new(0.1, -0.1, -0.3), 0.45, 1, &mut t);
    }
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 0.8), Vec3::new(0.0, 0.0, -1.0), Vec3::Y, 1.6);
    Scene::from_parts(t, mats, cam, Settings::default())
}

#[test]
fn white_furnace_is_two_everywhere() {
    // Walls of albedo 0.5 emitting 1 inside a closed box: L = 1 / (1 - 0.5) = 2.
    let acc = render(&furnace_scene(false), settings(24, 24, 4096), 256);
    assert_matches(&acc, &vec![2.0; 24 * 24], 8, "furnace");
}

#[test]
fn glass_sphere_vanishes_in_the_furnace() {
    let acc = render(&furnace_scene(true), settings(24, 24, 4096), 256);
    assert_matches(&acc, &vec![2.0; 24 * 24], 8, "furnace with a glass sphere");
}

/// Irradiance at the origin of the plane y = 0 from a Lambertian rectangle [x1, x2] x [z1, z2]
/// at height h facing down, radiance `l` (the corner form factor, by inclusion-exclusion).
fn irradiance_from_rectangle(l: f64, h: f64, x1: f64, x2: f64, z1: f64, z2: f64) -> f64 {
    let corner = |x: f64, z: f64| {
        let (a, b) = (x.abs() / h, z.abs() / h);
        let (sa, sb) = ((1.0 + a * a).sqrt(), (1.0 + b * b).sqrt());
        x.signum() * z.signum() * 0.5 * l * (a / sa * (b / sa).atan() + b / sb * (a / sb).atan())
    };
    corner(x2, z2) - corner(x1, z2) - corner(x2, z1) + corner(x1, z1)
}

#[test]
fn analytic_plane_under_a_square_emitter() {
    let (albedo, le, a, h) = (0.8f32, 10.0f32, 0.25f32, 1.0f32);
    let mats = vec![
        material("floor", MaterialKind::Diffuse, albedo, 0.0, 1.0),
        material("light", MaterialKind::Diffuse, 0.0, le, 1.0),
    ];
    let mut t = Vec::new();
    quad(Vec3::new(-20.0, 0.0, 20.0), Vec3::X * 40.0, Vec3::Z * -40.0, 0, &mut t);
    // Facing down: u x v = -y.
    quad(Vec3::new(-a, h, -a), Vec3::X * 2.0 * a, Vec3::Z * 2.0 * a, 1, &mut t);
    let (eye, target) = (Vec3::new(2.0, 0.8, 0.0), Vec3::ZERO);
    let cam = Camera::look_at(eye, target, Vec3::Y, 1f32.to_radians());
    let scene = Scene::from_parts(t, mats, cam, Settings::default());
    let (w, hgt) = (16u32, 16u32);

    // The expected radiance per pixel: the plane point its centre ray hits.
    let right = cam.forward.cross(cam.up).normalize();
    let tan = (cam.yfov * 0.5).tan();
    let expected: Vec<f32> = (0..hgt)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let nx = (2.0 * (x as f32 + 0.5) / w as f32 - 1.0) * tan;
            let ny = (1.0 - 2.0 * (y as f32 + 0.5) / hgt as f32) * tan;
            let d = cam.forward + nx * right + ny * cam.up;
            let p = eye + d * (-eye.y / d.y);
            let (px, pz) = (p.x as f64, p.z as f64);
            let e = irradiance_from_rectangle(
                le as f64,
                h as f64,
                -a as f64 - px,
                a as f64 - px,
                -a as f64 - pz,
                a as f64 - pz,
            );
            (albedo as f64 / std::f64::consts::PI * e) as f32
        })
        .collect();
    for depth in [2, 8] {
        let acc = render(&scene, settings(w, hgt, depth), 256);
        assert_matches(&acc, &expected, 8, &format!("analytic, max depth {depth}"));
        // The test has power: the standard error is a small fraction of the signal.
        let var: f64 = acc.variance().iter().map(|v| v[0] as f64).sum::<f64>() / (w * hgt) as f64;
        let rel_se = (var / (256.0 * (w * hgt) as f64)).sqrt() / expected[0] as f64;
        assert!(rel_se < 0.01, "too noisy to mean anything: relative standard error {rel_se}");
    }
}

fn cornell() -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cornell-wall.glb");
    scene::load(std::path::Path::new(path), &Default::default()).unwrap()
}

#[test]
fn same_seed_same_bits() {
    let s = cornell();
    let a = render(&s, settings(32, 32, 16), 3);
    let b = render(&s, settings(32, 32, 16), 3);
    assert!(a.sum == b.sum && a.sum_sq == b.sum_sq, "same seed, different images");
    let mut other = settings(32, 32, 16);
    other.seed = 7;
    let c = render(&s, other, 3);
    assert!(a.sum != c.sum, "a different seed gave the same image");
}

/// Tiles whose side is not a multiple of the 8 x 8 workgroup (and ones smaller than it) give
/// the default single tile's bits: each pixel is traced once, whatever the tiling. Before the
/// tile was rounded, a tile of 20 overran into its neighbours and doubled their seam pixels.
#[test]
fn odd_tiles_give_the_same_bits() {
    let s = cornell();
    let whole = render(&s, settings(44, 36, 8), 2);
    for tile in [20, 7, 1] {
        let mut tiled = settings(44, 36, 8);
        tiled.tile = tile;
        let t = render(&s, tiled, 2);
        assert!(t.sum == whole.sum && t.sum_sq == whole.sum_sq, "tile {tile}: other bits than one tile");
    }
}

/// Path regeneration changes which invocation traces a path, never the path: one path per
/// lane, a count that leaves a ragged last pass, and more paths per lane than the tile has
/// pixels all give the bits of the adapter's default, with tiles on and off.
#[test]
fn paths_per_lane_give_the_same_bits() {
    let s = cornell();
    let whole = render(&s, settings(44, 36, 8), 2);
    for (per_lane, tile) in [(1, 1024), (3, 1024), (5000, 1024), (3, 20)] {
        let mut set = settings(44, 36, 8);
        set.paths_per_lane = Some(per_lane);
        set.tile = tile;
        let t = render(&s, set, 2);
        assert!(
            t.sum == whole.sum && t.sum_sq == whole.sum_sq,
            "{per_lane} paths per lane, tile {tile}: other bits"
        );
    }
}

/// Lavapipe ends every loop of a SIMD group after 65,535 iterations of all its loops, without
/// an error: 65,536 pixels in one workgroup (1,024 paths per lane, hundreds of iterations
/// each) must come back as `StoppedEarly` there, not as an image with pixels never traced; on
/// an adapter without such a limit the frame must trace every path.
#[test]
fn a_kernel_that_stops_early_is_an_error() {
    let s = cornell();
    let mut set = settings(256, 256, 8);
    set.paths_per_lane = Some(1 << 16);
    let _g = lock();
    let mut r = Renderer::new(ctx(), &s, set).expect("renderer");
    match r.render_frame() {
        Err(gpu::GpuError::StoppedEarly(msg)) => {
            assert!(ctx().info.is_software(), "stopped early on {}: {msg}", ctx().info);
            assert!(msg.contains("paths per lane"), "{msg}");
        }
        Err(e) => panic!("{e}"),
        Ok(f) => assert!(!ctx().info.is_software(), "lavapipe traced {} rays in one workgroup", f.rays),
    }
}

#[test]
fn rays_through_edges_and_vertices_find_no_holes() {
    // A grid whose vertices lie exactly on the pixel-centre rays, lit from behind the camera:
    // a ray slipping between triangles would show a black pixel.
    let n = 17u32;
    let mats = vec![
        material("grid", MaterialKind::Diffuse, 0.8, 0.0, 1.0),
        material("light", MaterialKind::Diffuse, 0.0, 5.0, 1.0),
    ];
    let dist = 2.0f32;
    let fov = 0.8f32;
    let tan = (fov * 0.5).tan();
    let step = 2.0 * tan * dist / n as f32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let o = Vec3::new(-tan * dist + i as f32 * step, -tan * dist + j as f32 * step, -dist);
            // Centre-of-pixel rays go through o + step/2: put vertices there too by offsetting.
            let o = o + Vec3::new(step * 0.5, step * 0.5, 0.0) - Vec3::new(step, step, 0.0) * 0.5;
            quad(o, Vec3::X * step, Vec3::Y * step, 0, &mut t);
        }
    }
    quad(Vec3::new(-5.0, -5.0, 3.0), Vec3::Y * 10.0, Vec3::X * 10.0, 1, &mut t);
    let cam = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, fov);
    let scene = Scene::from_parts(t, mats, cam, Settings::default());
    let mut s = settings(n, n, 2);
    s.pixels = tracer::PixelSampler::Centre;
    let acc = render(&scene, s, 2);
    for (i, m) in acc.mean().iter().enumerate() {
        assert!(m[0] > 0.0, "pixel {i} found no surface: a ray slipped through an edge or vertex");
    }
}

#[test]
fn hard_cases_give_no_nan_or_inf() {
    let mats = vec![
        material("white", MaterialKind::Diffuse, 0.7, 0.0, 1.0),
        material("light", MaterialKind::Diffuse, 0.5, 4.0, 1.0),
        material("glass", MaterialKind::Dielectric, 1.0, 0.0, 1.5),
        material("black light", MaterialKind::Diffuse, 0.0, 0.0, 1.0),
    ];
    let mut base = Vec::new();
    quad(Vec3::new(-50.0, 0.0, 50.0), Vec3::X * 100.0, Vec3::Z * -100.0, 0, &mut base);
    quad(Vec3::new(-1.0, 3.0, -1.0), Vec3::X * 2.0, Vec3::Z * 2.0, 1, &mut base);
    // Degenerate triangles, one of them emissive: zero area, repeated vertices, collinear.
    let z = Vec3::new(0.3, 0.5, -1.0);
    for (p, m) in [([z, z, z], 1), ([z, z + Vec3::X, z + 2.0 * Vec3::X], 1), ([z, z, z + Vec3::Y], 0)] {
        base.push(Triangle { p, n: [Vec3::Y; 3], material: m });
    }
    // Opposite shading normals that cancel when interpolated.
    base.push(Triangle {
        p: [Vec3::new(-0.5, 0.2, -2.0), Vec3::new(0.5, 0.2, -2.0), Vec3::new(0.0, 0.9, -2.0)],
        n: [Vec3::Z, -Vec3::Z, Vec3::Z],
        material: 0,
    });
    let cases: Vec<(&str, Vec<Triangle>, Camera, u32)> = vec![
        (
            "grazing floor",
            base.clone(),
            Camera::look_at(Vec3::new(0.0, 1e-4, 5.0), Vec3::new(0.0, 1e-4, -5.0), Vec3::Y, 0.3),
            16,
        ),
        (
            "inside a closed box",
            {
                let mut t = base.clone();
                cube(Vec3::new(0.0, 1.0, 0.0), 0.5, false, 0, &mut t);
                t
            },
            Camera::look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 1.0, -1.0), Vec3::Y, 1.2),
            16,
        ),
        (
            "inside a glass sphere",
            {
                let mut t = base.clone();
                sphere(Vec3::new(0.0, 1.0, 0.0), 0.6, 2, &mut t);
                t
            },
            Camera::look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.3, 0.0, -1.0), Vec3::Y, 1.2),
            16,
        ),
        (
            "total internal reflection chains to the maximum depth",
            {
                let mut t = base.clone();
                cube(Vec3::new(0.0, 1.0, 0.0), 0.5, false, 2, &mut t);
                t
            },
            Camera::look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 1.05, 0.02), Vec3::Y, 0.2),
            64,
        ),
    ];
    for (name, t, cam, depth) in cases {
        let scene = Scene::from_parts(t, mats.clone(), cam, Settings::default());
        for d in [3, depth] {
            let acc = render(&scene, settings(16, 16, d), 4);
            assert!(acc.mean().iter().flatten().all(|x| x.is_finite() && *x >= 0.0), "{name}: bad pixel");
        }
    }
}

// ---- guided rendering: any record, good or bad, converges to the unguided image -----------

use record::{Curve, IrradianceRecord};
use tracer::Guiding;

fn render_guided(
    scene: &Scene,
    settings: RenderSettings,
    spp: u32,
    grid: &voxel::VoxelGrid,
    records: &[IrradianceRecord],
    alpha: f32,
) -> Accumulation {
    let _g = lock();
    let uploaded = Guiding::upload(ctx(), grid, records, Curve::DEFAULT).expect("upload");
    let mut r = Renderer::guided(ctx(), scene, settings, &uploaded.guiding(alpha)).expect("renderer");
    for _ in 0..spp {
        assert_eq!(r.render_frame().expect("frame").nonfinite, 0, "the kernel counted NaN/Inf samples");
    }
    let acc = r.accumulation().expect("readback");
    assert!(acc.sum.iter().chain(&acc.sum_sq).flatten().all(|x| x.is_finite()), "non-finite pixel");
    acc
}

/// Per-tile and image-wide z-scores of the difference of two independent estimates.
fn assert_same_mean(a: &Accumulation, b: &Accumulation, tile: u32, what: &str) {
    let (ma, va, mb, vb) = (a.mean(), a.variance(), b.mean(), b.variance());
    let tiles_x = a.width.div_ceil(tile);
    let tiles = tiles_x * a.height.div_ceil(tile);
    let bound = z_bound(3 * (tiles as usize + 1));
    let z_of = |idx: &[usize]| -> [f64; 3] {
        std::array::from_fn(|c| {
            let d: f64 = idx.iter().map(|&i| (ma[i][c] - mb[i][c]) as f64).sum();
            let v: f64 = idx
                .iter()
                .map(|&i| va[i][c] as f64 / a.frames as f64 + vb[i][c] as f64 / b.frames as f64)
                .sum();
            if v == 0.0 { if d == 0.0 { 0.0 } else { f64::INFINITY } } else { d / v.sqrt() }
        })
    };
    let all: Vec<usize> = (0..ma.len()).collect();
    let z = z_of(&all);
    assert!(z.iter().all(|z| z.abs() < bound), "{what}: image means differ by z = {z:?} (bound {bound:.2})");
    for t in 0..tiles {
        let (tx, ty) = (t % tiles_x, t / tiles_x);
        let idx: Vec<usize> = all
            .iter()
            .copied()
            .filter(|&i| (i as u32 % a.width) / tile == tx && (i as u32 / a.width) / tile == ty)
            .collect();
        let z = z_of(&idx);
        assert!(
            z.iter().all(|z| z.abs() < bound),
            "{what}: tile ({tx}, {ty}) differs by z = {z:?} (bound {bound:.2})"
        );
    }
}

/// Records that favour the direction towards `light` from each voxel centre (a plausible
/// guide when `light` is right, a misleading one when it is not), plus optional noise.
fn records_towards(grid: &voxel::VoxelGrid, light: Vec3, noise: f32, seed: u32) -> Vec<IrradianceRecord> {
    let mut h = seed.wrapping_mul(0x9e37_79b9) | 1;
    let mut rnd = move || {
        h ^= h << 13;
        h ^= h >> 17;
        h ^= h << 5;
        (h >> 8) as f32 / 16_777_216.0
    };
    (0..grid.count())
        .map(|i| {
            let c = grid.voxel_center(grid.coords(i));
            let to = (light - c).normalize_or_zero();
            let bins: [f32; 128] = std::array::from_fn(|b| {
                let d = record::bin_center(b as u32);
                d.dot(to).max(0.0).powi(16) + noise * rnd()
            });
            record::quantize_bins(&bins, Curve::DEFAULT)
        })
        .collect()
}

#[test]
fn guided_furnace_is_two_with_any_record() {
    let s = furnace_scene(true);
    let grid = voxel::VoxelGrid::padded(s.bounds, [3, 3, 3]).unwrap();
    let uniform = vec![IrradianceRecord::filled(15); grid.count()];
    let noisy = records_towards(&grid, Vec3::new(3.0, 1.0, 0.0), 1.0, 11);
    let mut one_bin = IrradianceRecord::EMPTY;
    one_bin.set(37, 15);
    for (name, recs) in
        [("uniform", uniform), ("noisy", noisy), ("one saturated bin", vec![one_bin; grid.count()])]
    {
        let acc = render_guided(&s, settings(24, 24, 4096), 192, &grid, &recs, 0.5);
        assert_matches(&acc, &vec![2.0; 24 * 24], 8, &format!("guided furnace, {name} records"));
    }
}

#[test]
fn guided_equals_unguided_on_the_cornell_wall_with_good_and_bad_guides() {
    let s = cornell();
    let grid = voxel::VoxelGrid::padded(s.bounds, s.settings.voxel_dims).unwrap();
    let light = Vec3::new(0.5, 1.99, -0.3);
    let st = settings(32, 32, 16);
    let unguided = render(&s, st, 256);
    for (name, recs, alpha) in [
        ("towards the light", records_towards(&grid, light, 0.01, 1), 0.5),
        ("towards a wrong light", records_towards(&grid, Vec3::new(-0.9, 0.1, 0.9), 0.0, 2), 0.5),
        ("noise", records_towards(&grid, light, 100.0, 3), 0.9),
    ] {
        let mut sg = st;
        sg.seed = 99;
        let guided = render_guided(&s, sg, 256, &grid, &recs, alpha);
        assert_same_mean(&unguided, &guided, 8, &format!("cornell-wall, guide {name}"));
    }
}

#[test]
fn guided_equals_unguided_on_the_underwater_scene() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/underwater.glb");
    let s = scene::load(std::path::Path::new(path), &Default::default()).unwrap();
    let grid = voxel::VoxelGrid::padded(s.bounds, s.settings.voxel_dims).unwrap();
    let st = settings(24, 24, 16);
    let unguided = render(&s, st, 256);
    let mut sg = st;
    sg.seed = 5;
    let recs = records_towards(&grid, Vec3::new(0.0, 10.0, 0.0), 0.05, 4);
    let guided = render_guided(&s, sg, 256, &grid, &recs, 0.5);
    // Caustic fireflies make small tiles' variance estimates unreliable: whole-image halves.
    assert_same_mean(&unguided, &guided, 12, "underwater");
}

#[test]
fn guided_hard_cases_give_no_nan() {
    let s = cornell();
    // A grid covering only part of the scene: vertices outside it see an empty record.
    let mut b = s.bounds;
    b.max.x = 0.0;
    b.max.y = 1.0;
    let grid = voxel::VoxelGrid::new(b, [4, 4, 4]).unwrap();
    let mut one = IrradianceRecord::EMPTY;
    one.set(0, 15);
    one.set(127, 15);
    for recs in [vec![one; grid.count()], vec![IrradianceRecord::EMPTY; grid.count()]] {
        for alpha in [0.0, 0.5, 1.0] {
            render_guided(&s, settings(16, 16, 16), 4, &grid, &recs, alpha);
        }
    }
}
