//! BVH tests: brute-force agreement, structure, depth bound, watertightness, bad input.

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use scene::Triangle;
use std::mem::{offset_of, size_of};
mod common;

use common::{grid_cube, icosphere, moved, tri};
use tracer::bvh::packed::{BOX_SPAN, box_space, decode_bounds, leaf_of};
use tracer::bvh::{BuildOptions, Bvh, BvhNode, GpuTriangle, MAX_DEPTH, Ray, STACK_SIZE, intersect_triangle};

fn rand_vec(rng: &mut Pcg64, lo: f32, hi: f32) -> Vec3 {
    Vec3::new(rng.random_range(lo..hi), rng.random_range(lo..hi), rng.random_range(lo..hi))
}

fn rand_dir(rng: &mut Pcg64) -> Vec3 {
    loop {
        let v = rand_vec(rng, -1.0, 1.0);
        let l = v.length_squared();
        if l > 1e-4 && l <= 1.0 {
            return v / l.sqrt();
        }
    }
}

/// Triangles of log-uniform size (0.005 .. 0.5) around uniform centres in [-1, 1]^3.
fn soup(seed: u64, n: usize) -> Vec<Triangle> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let c = rand_vec(&mut rng, -1.0, 1.0);
            let s = 0.005 * 100f32.powf(rng.random::<f32>());
            tri(
                c + s * rand_dir(&mut rng),
                c + s * rand_dir(&mut rng),
                c + s * rand_dir(&mut rng),
                i as u32 % 7,
            )
        })
        .collect()
}

/// The nearest hit by testing every triangle in input order: `(t, prim, u, v)`.
fn brute(tris: &[Triangle], o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, u32, f32, f32)> {
    let ray = Ray::new(o, d)?;
    let mut best = None;
    let mut closest = t_max;
    for (i, t) in tris.iter().enumerate() {
        if let Some((th, u, v)) = intersect_triangle(&ray, t.p[0], t.p[1], t.p[2], closest) {
            closest = th;
            best = Some((th, i as u32, u, v));
        }
    }
    best
}

/// A random ray: mostly random directions, some axis-aligned (zero components), some with a
/// finite `t_max`.
fn rand_ray(rng: &mut Pcg64) -> (Vec3, Vec3, f32) {
    let o = rand_vec(rng, -1.5, 1.5);
    let d = match rng.random_range(0..8) {
        0 => {
            let mut d = Vec3::ZERO;
            d[rng.random_range(0..3)] = if rng.random::<bool>() { 1.0 } else { -1.0 };
            d
        }
        1 => {
            let mut d = rand_dir(rng);
            d[rng.random_range(0..3)] = 0.0;
            d
        }
        // Not unit length.
        2 => rand_dir(rng) * rng.random_range(0.1..10.0),
        _ => rand_dir(rng),
    };
    let t_max = if rng.random_range(0..4) == 0 { rng.random_range(0.0..3.0) } else { f32::INFINITY };
    (o, d, t_max)
}

/// Compares the BVH with brute force on `rays` random rays; returns the number of hits.
fn check_against_brute(tris: &[Triangle], bvh: &Bvh, seed: u64, rays: usize) -> usize {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut hits = 0;
    for r in 0..rays {
        let (o, d, t_max) = rand_ray(&mut rng);
        let want = brute(tris, o, d, t_max);
        let got = bvh.intersect(o, d, t_max);
        match (want, got) {
            (None, None) => {}
            (Some((t, prim, u, v)), Some(h)) => {
                hits += 1;
                assert_eq!(h.t, t, "ray {r}: t differs (prims {prim} vs {})", h.prim);
                if h.prim != prim {
                    // An exact tie: the other triangle must give the same t.
                    let p = &tris[h.prim as usize].p;
                    let ray = Ray::new(o, d).unwrap();
                    let other = intersect_triangle(&ray, p[0], p[1], p[2], f32::INFINITY).map(|x| x.0);
                    assert_eq!(other, Some(t), "ray {r}: prim {} instead of {prim}", h.prim);
                } else {
                    assert_eq!((h.u, h.v), (u, v), "ray {r}");
                }
            }
            (w, g) => panic!("ray {r} o={o} d={d} t_max={t_max}: brute {w:?}, bvh {g:?}"),
        }
        assert_eq!(bvh.occluded(o, d, t_max), want.is_some(), "ray {r}: occluded");
        if let Some((t, ..)) = want {
            // Nothing strictly before the nearest hit.
            let before = brute(tris, o, d, t);
            assert_eq!(bvh.occluded(o, d, t), before.is_some(), "ray {r}: occluded before nearest");
        }
    }
    hits
}

/// Walks the tree: every node reached once, children after their parent and inside its box,
/// leaves' triangles inside the leaf box, leaf ranges partition the triangles. Returns the
/// largest leaf depth.
fn check_structure(tris: &[Triangle], bvh: &Bvh, max_leaf: u32) -> u32 {
    let nodes = bvh.nodes();
    let n = tris.len();
    assert_eq!(bvh.triangles().len(), n);
    assert_eq!(bvh.perm().len(), n);
    let mut seen = vec![false; n];
    for &p in bvh.perm() {
        assert!(!seen[p as usize], "triangle {p} twice in perm");
        seen[p as usize] = true;
    }
    assert!(seen.iter().all(|&s| s), "perm misses a triangle");
    for (i, &p) in bvh.perm().iter().enumerate() {
        assert_eq!(bvh.triangles()[i], GpuTriangle::new(&tris[p as usize]));
    }

    let inside = |inner_min: Vec3, inner_max: Vec3, node: &BvhNode| {
        inner_min.cmpge(node.min()).all() && inner_max.cmple(node.max()).all()
    };
    let mut visited = vec![false; nodes.len()];
    let mut covered = vec![0u32; n];
    let mut max_depth = 0;
    let mut stack = vec![(0usize, 0u32)];
    while let Some((i, depth)) = stack.pop() {
        assert!(!visited[i], "node {i} reached twice");
        visited[i] = true;
        let node = &nodes[i];
        if node.is_leaf() {
            max_depth = max_depth.max(depth);
            assert!(node.count <= max_leaf, "leaf of {} > {max_leaf}", node.count);
            for t in node.left_or_first..node.left_or_first + node.count {
                covered[t as usize] += 1;
                let [a, b, c] = bvh.triangles()[t as usize].vertices();
                let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
                // Strictly inside: the padding keeps triangles off the box faces.
                assert!(
                    lo.cmpgt(node.min()).all() && hi.cmplt(node.max()).all(),
                    "triangle {t} not inside leaf {i}"
                );
            }
        } else {
            let l = node.left_or_first as usize;
            assert!(l > i && l + 1 < nodes.len(), "node {i}: children {l} out of order");
            for c in [l, l + 1] {
                assert!(inside(nodes[c].min(), nodes[c].max(), node), "child {c} not inside {i}");
                stack.push((c, depth + 1));
            }
        }
    }
    assert!(visited.iter().all(|&v| v), "unreachable nodes");
    assert!(covered.iter().all(|&c| c == 1), "leaf ranges do not partition the triangles");
    assert_eq!(max_depth, bvh.depth());
    assert!(max_depth <= MAX_DEPTH);
    check_records(bvh);
    max_depth
}

/// The packed records are the f32 tree: walked from the root link in step with the nodes,
/// every record is reached once, leaf links name the node's triangles, and every decoded f16
/// box contains its node's f32 box in box space, at most 2^-10 of the box space's span larger
/// on a side (finite bounds; non-finite ones are f16's extremes). Returns the f16 boxes' total
/// surface area over the f32 boxes' (finite boxes).
fn check_records(bvh: &Bvh) -> f64 {
    let (nodes, records) = (bvh.nodes(), bvh.records());
    let space = box_space(records);
    assert!(space.scale.is_finite() && space.scale > 0.0 && space.scale.log2().fract() == 0.0);
    let to_box = |a: usize, x: f32| (x as f64 - space.origin[a] as f64) * space.scale as f64;
    let mut reached = vec![false; records.len()];
    reached[0] = true;
    let mut stack = vec![(0usize, records[0].b)];
    if bvh.is_empty() {
        assert_eq!((records.len(), leaf_of(records[0].b.link)), (1, Some((0, 0))));
        return 1.0;
    }
    let half_area = |e: [f64; 3]| e[0] * e[1] + e[1] * e[2] + e[2] * e[0];
    let (mut area16, mut area32) = (0.0, 0.0);
    while let Some((i, child)) = stack.pop() {
        let n = &nodes[i];
        let (min, max) = decode_bounds(child.bounds);
        let tight = [0, 1, 2].map(|a| to_box(a, n.max[a]) - to_box(a, n.min[a]));
        if tight.iter().all(|e| e.is_finite()) {
            area32 += half_area(tight);
            area16 += half_area([0, 1, 2].map(|a| (max[a] - min[a]) as f64));
        }
        for a in 0..3 {
            let (lo, hi) = (to_box(a, n.min[a]), to_box(a, n.max[a]));
            if lo.is_finite() {
                assert!(lo.abs() <= BOX_SPAN, "node {i}: {lo} outside box space");
                assert!(
                    (min[a] as f64) <= lo && lo - (min[a] as f64) <= BOX_SPAN / 1024.0,
                    "node {i} min {a}"
                );
            }
            if hi.is_finite() {
                assert!(hi.abs() <= BOX_SPAN, "node {i}: {hi} outside box space");
                assert!(
                    (max[a] as f64) >= hi && (max[a] as f64) - hi <= BOX_SPAN / 1024.0,
                    "node {i} max {a}"
                );
            }
        }
        match leaf_of(child.link) {
            Some(leaf) => assert_eq!(leaf, (n.left_or_first, n.count), "node {i}: leaf link"),
            None => {
                let r = child.link as usize;
                assert!(!n.is_leaf() && !reached[r], "node {i}: record {r}");
                reached[r] = true;
                let l = n.left_or_first as usize;
                stack.extend([(l, records[r].a), (l + 1, records[r].b)]);
            }
        }
    }
    assert!(reached.iter().all(|&r| r), "unreached records");
    if area32 > 0.0 { area16 / area32 } else { 1.0 }
}

/// The f16 boxes are relative to the scene's own centre and size: soups far from the origin,
/// tiny and huge give the brute force's hits exactly, with f16 boxes within 2 % of the f32
/// boxes' area.
#[test]
fn box_space_follows_the_scene() {
    let base = soup(11, 400);
    for (offset, scale) in [(Vec3::ZERO, 1e-6), (Vec3::ZERO, 1e6), (Vec3::new(1000.0, -3000.0, 50.0), 1.0)] {
        let tris = moved(&base, offset, scale);
        let bvh = Bvh::build(&tris);
        check_structure(&tris, &bvh, 4);
        let inflation = check_records(&bvh);
        assert!(inflation < 1.02, "offset {offset}, scale {scale}: f16 boxes {inflation} x the f32 area");
        let mut rng = Pcg64::seed_from_u64(5);
        for r in 0..2000 {
            let (o, d, t_max) = rand_ray(&mut rng);
            let (o, t_max) = (o * scale + offset, t_max * scale);
            let want = brute(&tris, o, d, t_max).map(|h| h.0);
            assert_eq!(
                bvh.intersect(o, d, t_max).map(|h| h.t),
                want,
                "offset {offset}, scale {scale}: ray {r}"
            );
        }
    }
}

#[test]
fn gpu_layouts() {
    assert_eq!(size_of::<BvhNode>(), 32);
    assert_eq!(offset_of!(BvhNode, min), 0);
    assert_eq!(offset_of!(BvhNode, left_or_first), 12);
    assert_eq!(offset_of!(BvhNode, max), 16);
    assert_eq!(offset_of!(BvhNode, count), 28);
    assert_eq!(size_of::<tracer::bvh::BvhPair>(), 32);
    assert_eq!(offset_of!(tracer::bvh::BvhChild, link), 12);
    assert_eq!(size_of::<GpuTriangle>(), 48);
    assert_eq!(offset_of!(GpuTriangle, v0), 0);
    assert_eq!(offset_of!(GpuTriangle, material), 12);
    assert_eq!(offset_of!(GpuTriangle, v1), 16);
    assert_eq!(offset_of!(GpuTriangle, light_pdf), 28);
    assert_eq!(offset_of!(GpuTriangle, v2), 32);
    assert_eq!(offset_of!(GpuTriangle, pad1), 44);
    assert!(STACK_SIZE >= MAX_DEPTH as usize);

    let t = tri(Vec3::X, Vec3::Y, Vec3::Z, 5);
    let g = GpuTriangle::new(&t);
    let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&g));
    assert_eq!(words[3], 5);
    assert_eq!(f32::from_bits(words[4]), 0.0);
    assert_eq!(f32::from_bits(words[5]), 1.0);
    assert_eq!(g.vertices(), t.p);
}

#[test]
fn matches_brute_force_on_random_soups() {
    for (seed, n) in [(1, 1), (2, 2), (3, 3), (4, 5), (5, 17), (6, 100), (7, 1000), (8, 3000)] {
        let tris = soup(seed, n);
        let bvh = Bvh::build(&tris);
        check_structure(&tris, &bvh, 4);
        let hits = check_against_brute(&tris, &bvh, seed + 100, 3000);
        if n >= 1000 {
            assert!(hits > 300, "n={n}: only {hits} hits; the test is too weak");
        }
    }
}

#[test]
fn options_variants_match_brute_force() {
    let tris = soup(11, 1500);
    for (bins, leaf) in [(2, 1), (8, 2), (16, 4), (32, 4), (64, 8), (16, 16)] {
        let opts = BuildOptions { bins, max_leaf_size: leaf, ..Default::default() };
        let bvh = Bvh::build_with(&tris, &opts);
        check_structure(&tris, &bvh, leaf);
        check_against_brute(&tris, &bvh, 12, 1000);
    }
}

#[test]
fn parallel_build_equals_sequential() {
    let tris = soup(21, 20_000);
    let par = Bvh::build(&tris);
    let seq = Bvh::build_with(&tris, &BuildOptions { parallel: false, ..Default::default() });
    assert_eq!(par.nodes(), seq.nodes());
    assert_eq!(par.records(), seq.records());
    assert_eq!(par.perm(), seq.perm());
    assert_eq!(par.depth(), seq.depth());
    check_structure(&tris, &par, 4);
    check_against_brute(&tris, &par, 22, 300);
    let s = par.stats();
    assert!(s.sah.is_finite() && s.sah > 0.0);
    assert_eq!(s.nodes, 2 * s.leaves - 1);
}

/// Triangles whose sizes and positions grow geometrically: the SAH cuts off one small
/// triangle at a time, so an unbounded builder would make a chain as deep as the input.
fn chain(n: usize) -> Vec<Triangle> {
    (0..n)
        .map(|i| {
            let x = 2f32.powi(i as i32) * 1e-30;
            let s = x * 0.05;
            tri(Vec3::new(x, 0.0, 0.0), Vec3::new(x + s, 0.0, 0.0), Vec3::new(x, s, s), 0)
        })
        .collect()
}

#[test]
fn depth_bound_holds() {
    let tris = chain(100);
    let free = Bvh::build(&tris);
    let d = check_structure(&tris, &free, 4);
    assert!(d >= MAX_DEPTH - 4, "the chain should come near the bound, not {d}");
    check_against_brute(&tris, &free, 31, 500);
    for limit in [6, 10, 20] {
        let bvh = Bvh::build_with(&tris, &BuildOptions { max_depth: limit, ..Default::default() });
        let d = check_structure(&tris, &bvh, 4);
        assert!(d <= limit, "depth {d} > {limit}");
        check_against_brute(&tris, &bvh, 32, 500);
    }
    // A limit below what the input needs is raised to the least possible depth.
    let bvh = Bvh::build_with(&tris, &BuildOptions { max_depth: 1, ..Default::default() });
    assert_eq!(check_structure(&tris, &bvh, 4), 5); // ceil(log2(100 / 4))
}

/// Shoots from `origins` at every vertex, every edge midpoint and random directions of a closed
/// mesh; every ray must hit (BVH and brute force both).
fn assert_watertight(tris: &[Triangle], origins: &[Vec3], seed: u64) {
    let bvh = Bvh::build(tris);
    check_structure(tris, &bvh, 4);
    let mut targets: Vec<Vec3> = Vec::new();
    for t in tris {
        for e in 0..3 {
            targets.push(t.p[e]);
            targets.push((t.p[e] + t.p[(e + 1) % 3]) * 0.5);
        }
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut misses = 0;
    let mut brute_misses = 0;
    let mut rays = 0;
    for &o in origins {
        let mut dirs: Vec<Vec3> = targets.iter().map(|&p| p - o).collect();
        dirs.extend((0..2000).map(|_| rand_dir(&mut rng)));
        for d in dirs {
            rays += 1;
            if bvh.intersect(o, d, f32::INFINITY).is_none() {
                misses += 1;
            }
            if !bvh.occluded(o, d, f32::INFINITY) {
                misses += 1;
            }
            if rays % 7 == 0 && brute(tris, o, d, f32::INFINITY).is_none() {
                brute_misses += 1;
            }
        }
    }
    assert_eq!(
        (misses, brute_misses),
        (0, 0),
        "{misses} BVH / {brute_misses} brute-force misses of {rays} rays"
    );
}

#[test]
fn watertight_icosphere() {
    let tris = icosphere(3);
    let origins =
        [Vec3::ZERO, Vec3::new(0.3, -0.2, 0.1), Vec3::new(-0.61, 0.4, 0.55), Vec3::new(0.0, 0.9, 0.0)];
    assert_watertight(&tris, &origins, 41);
}

#[test]
fn watertight_grid_cube() {
    // Origins on the axes and on grid planes make ray directions with zero components and rays
    // that run along the flat (axis-aligned) leaf boxes.
    let tris = grid_cube(8);
    let origins = [
        Vec3::ZERO,
        Vec3::new(0.25, 0.0, 0.0),
        Vec3::new(0.5, 0.5, -0.25),
        Vec3::new(-0.3, 0.123, 0.77),
        Vec3::new(0.999, -0.999, 0.5),
    ];
    assert_watertight(&tris, &origins, 42);
}

#[test]
fn rays_at_shared_vertices_and_edges_of_a_plane_hit() {
    // A flat grid in z = 0 (every box is flat in z) hit straight down (d with zero x, y) at
    // every vertex and edge midpoint, and obliquely at the same points.
    let tris = grid_cube(6);
    let plane: Vec<Triangle> = tris.into_iter().filter(|t| t.p.iter().all(|p| p.z == 1.0)).collect();
    assert_eq!(plane.len(), 72);
    let bvh = Bvh::build(&plane);
    let mut targets = Vec::new();
    for i in 0..=12 {
        for j in 0..=12 {
            let p = Vec3::new(-1.0 + i as f32 / 6.0, -1.0 + j as f32 / 6.0, 1.0);
            if p.x.abs() < 1.0 && p.y.abs() < 1.0 {
                targets.push(p);
            }
        }
    }
    for t in &plane {
        for e in 0..3 {
            targets.push(t.p[e]);
            targets.push((t.p[e] + t.p[(e + 1) % 3]) * 0.5);
        }
    }
    let mut misses = Vec::new();
    for &p in &targets {
        if p.x.abs() >= 1.0 || p.y.abs() >= 1.0 {
            continue; // the plane's outer border
        }
        for o in [p + Vec3::Z, p + Vec3::new(0.3, -0.2, 2.0), p - Vec3::Z, p + Vec3::new(0.0, 0.5, 1.0)] {
            if bvh.intersect(o, p - o, f32::INFINITY).is_none() {
                misses.push((o, p));
            }
        }
    }
    assert!(misses.is_empty(), "{} misses, e.g. {:?}", misses.len(), &misses[..misses.len().min(4)]);
}

#[test]
fn degenerate_triangles_do_not_panic_or_hit() {
    let mut tris = soup(51, 300);
    let p = Vec3::new(0.1, 0.2, 0.3);
    // Points, collinear triangles, repeated vertices, a huge sliver.
    for i in 0..200 {
        let q = p + Vec3::splat(i as f32 * 0.01);
        tris.push(tri(q, q, q, 9));
        tris.push(tri(q, q + Vec3::X * 0.1, q + Vec3::X * 0.3, 9));
        tris.push(tri(q, q + Vec3::Y, q, 9));
    }
    tris.push(tri(Vec3::splat(-1.0), Vec3::splat(1.0), Vec3::splat(0.0), 9));
    // Every triangle at one point: nothing to bin.
    let same: Vec<Triangle> = (0..50).map(|_| tri(p, p, p, 0)).collect();
    for set in [&tris, &same] {
        let bvh = Bvh::build(set);
        check_structure(set, &bvh, 4);
        let mut rng = Pcg64::seed_from_u64(52);
        for _ in 0..2000 {
            let (o, d, t_max) = rand_ray(&mut rng);
            if let Some(h) = bvh.intersect(o, d, t_max) {
                assert_ne!(set[h.prim as usize].material, 9, "hit a degenerate triangle");
            }
        }
    }
    check_against_brute(&tris, &Bvh::build(&tris), 53, 2000);
}

#[test]
fn non_finite_input_does_not_panic() {
    let tris = soup(61, 200);
    let bvh = Bvh::build(&tris);
    let o = Vec3::new(0.0, 0.0, -3.0);
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    for (o, d) in [
        (Vec3::splat(nan), Vec3::Z),
        (o, Vec3::splat(nan)),
        (o, Vec3::new(0.0, inf, 1.0)),
        (Vec3::new(inf, 0.0, 0.0), Vec3::Z),
        (o, Vec3::ZERO),
    ] {
        assert_eq!(bvh.intersect(o, d, inf), None);
        assert!(!bvh.occluded(o, d, inf));
    }
    for t_max in [nan, -1.0, 0.0, -inf] {
        assert_eq!(bvh.intersect(o, Vec3::Z, t_max), None);
        assert!(!bvh.occluded(o, Vec3::Z, t_max));
    }
    // Denormal and huge directions.
    let _ = bvh.intersect(o, Vec3::new(1e-40, 1e-41, 1e-38), inf);
    let _ = bvh.intersect(o, Vec3::new(1e38, -3e38, 1e30), inf);

    // Non-finite vertices: built and traversed without panicking, never hit.
    let mut bad = soup(62, 100);
    bad.push(tri(Vec3::splat(nan), Vec3::ONE, Vec3::ZERO, 9));
    bad.push(tri(Vec3::new(inf, 0.0, 0.0), Vec3::ONE, Vec3::ZERO, 9));
    bad.push(tri(Vec3::splat(-inf), Vec3::splat(inf), Vec3::splat(nan), 9));
    let bvh = Bvh::build(&bad);
    assert_eq!(bvh.perm().len(), bad.len());
    let mut rng = Pcg64::seed_from_u64(63);
    for _ in 0..1000 {
        let (o, d, t_max) = rand_ray(&mut rng);
        if let Some(h) = bvh.intersect(o, d, t_max) {
            assert!(h.t.is_finite());
        }
        let _ = bvh.occluded(o, d, t_max);
    }
}

#[test]
fn empty_input_gives_empty_bvh() {
    let bvh = Bvh::build(&[]);
    assert!(bvh.is_empty());
    assert_eq!(bvh.nodes().len(), 1);
    let root = bvh.nodes()[0];
    assert_eq!((root.count, root.left_or_first), (0, 0), "the empty sentinel");
    assert!(bvh.triangles().is_empty() && bvh.perm().is_empty());
    assert_eq!(bvh.depth(), 0);
    assert_eq!(bvh.intersect(Vec3::ZERO, Vec3::Z, f32::INFINITY), None);
    assert!(!bvh.occluded(Vec3::ZERO, Vec3::Z, f32::INFINITY));
    assert_eq!(bvh.stats().sah, 0.0);
}

#[test]
fn single_triangle_hit_details() {
    let t = tri(Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0), 3);
    let bvh = Bvh::build(&[t]);
    assert_eq!(bvh.nodes().len(), 1);
    assert_eq!(bvh.nodes()[0].count, 1);
    let h = bvh.intersect(Vec3::new(0.25, 0.5, 0.0), Vec3::Z, f32::INFINITY).unwrap();
    assert_eq!(h.prim, 0);
    assert!((h.t - 1.0).abs() < 1e-6);
    assert!((h.u - 0.25).abs() < 1e-6 && (h.v - 0.5).abs() < 1e-6, "{h:?}");
    // Back side and non-unit direction: t is in multiples of d.
    let h = bvh.intersect(Vec3::new(0.25, 0.5, 3.0), Vec3::new(0.0, 0.0, -4.0), f32::INFINITY).unwrap();
    assert!((h.t - 0.5).abs() < 1e-6);
    // t_max is exclusive, and hits behind the origin do not count.
    assert!(bvh.intersect(Vec3::new(0.25, 0.5, 0.0), Vec3::Z, 0.999).is_none());
    assert!(bvh.intersect(Vec3::new(0.25, 0.5, 2.0), Vec3::Z, f32::INFINITY).is_none());
}

#[test]
fn project_scenes_match_brute_force() {
    // The shipped scenes (committed; `cargo xtask scenes` makes them): a missing one is a
    // failure, not a skip, so the test cannot pass without having traced them. Rays from inside
    // their bounds.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for (file, rays) in [("cornell-wall.glb", 1500), ("underwater.glb", 300)] {
        let path = dir.join(file);
        assert!(path.exists(), "{} is missing: run `cargo xtask scenes`", path.display());
        let scene = scene::load(&path, &scene::LoadOptions::default()).expect("scene loads");
        let tris = scene.triangles;
        let bvh = Bvh::build(&tris);
        check_structure(&tris, &bvh, 4);
        let (lo, hi) = (scene.bounds.min, scene.bounds.max);
        let mut rng = Pcg64::seed_from_u64(71);
        let mut hits = 0;
        for r in 0..rays {
            let u = Vec3::new(rng.random(), rng.random(), rng.random());
            let o = lo + (hi - lo) * (0.05 + 0.9 * u);
            let d = rand_dir(&mut rng);
            let want = brute(&tris, o, d, f32::INFINITY).map(|h| h.0);
            let got = bvh.intersect(o, d, f32::INFINITY).map(|h| h.t);
            assert_eq!(got, want, "{file} ray {r}");
            hits += got.is_some() as usize;
        }
        assert!(hits > rays / 5, "{file}: only {hits} of {rays} rays hit");
    }
}
