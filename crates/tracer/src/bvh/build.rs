//! Top-down binned SAH builder (Wald 2007): bins over the centroids of the triangles' boxes on
//! all three axes; nodes of at most [`SWEEP_MAX`] triangles get an exact SAH sweep over their
//! sorted centroids instead. SAH leaf/split decision, object-median fallback when no split
//! exists or a split would break the depth bound; subtrees of at least [`PARALLEL_MIN`]
//! triangles are built in parallel with `rayon::join` (deterministic: the same tree as a
//! sequential build).

use super::{Bvh, BvhNode, GpuTriangle, MAX_DEPTH, packed};
use glam::{Vec3, Vec3A, Vec4};
use scene::Triangle;

/// Largest bin count [`BuildOptions::bins`] accepts.
pub const MAX_BINS: usize = 64;

/// Subtrees with at least this many triangles are built on two rayon tasks.
const PARALLEL_MIN: usize = 4096;

/// Builder settings. Defaults: 32 bins, leaves of at most 4, both SAH costs 1, parallel.
/// Measured on the project's scenes (`cargo bench -p tracer --bench bvh`): 32 bins instead of
/// 16 lower the SAH cost by 4% on `cornell-wall.glb` and 0.04% on `underwater.glb` for a
/// few ms more on the latter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuildOptions {
    /// SAH bins per axis (2..=64).
    pub bins: usize,
    /// Largest leaf, clamped to `1..=`[`packed::MAX_LEAF_SIZE`] (a link's 4 bits of count). A
    /// node this small or smaller becomes a leaf when the SAH says a
    /// leaf is cheaper than its best split; larger nodes are always split.
    pub max_leaf_size: u32,
    /// SAH cost of visiting an interior node, relative to `intersection_cost`.
    pub traversal_cost: f32,
    /// SAH cost of one ray/triangle test.
    pub intersection_cost: f32,
    /// Largest leaf depth; clamped to [`MAX_DEPTH`] (the traversal stack's bound).
    pub max_depth: u32,
    /// Build large subtrees on rayon's pool.
    pub parallel: bool,
}

impl Default for BuildOptions {
    fn default() -> Self {
        BuildOptions {
            bins: 32,
            max_leaf_size: 4,
            traversal_cost: 1.0,
            intersection_cost: 1.0,
            max_depth: MAX_DEPTH,
            parallel: true,
        }
    }
}

/// A triangle's box, the unit the builder partitions (32 bytes, two aligned SIMD loads). The
/// input index rides in `min.w` as raw bits; every use of the boxes ignores `w`.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
struct PrimRef {
    min: Vec4,
    max: Vec4,
}

impl PrimRef {
    fn new(min: Vec3, max: Vec3, idx: u32) -> Self {
        PrimRef { min: min.extend(f32::from_bits(idx)), max: max.extend(0.0) }
    }
    #[inline(always)]
    fn min(&self) -> Vec3A {
        Vec3A::from_vec4(self.min)
    }
    #[inline(always)]
    fn max(&self) -> Vec3A {
        Vec3A::from_vec4(self.max)
    }
    /// Twice the box centre (the factor 2 cancels out of every use).
    #[inline(always)]
    fn centroid2(&self) -> Vec3A {
        self.min() + self.max()
    }
    fn idx(&self) -> u32 {
        self.min.w.to_bits()
    }
}

/// Box in SIMD form; `min > max` means empty.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    min: Vec3A,
    max: Vec3A,
}

impl Bounds {
    const EMPTY: Bounds = Bounds { min: Vec3A::splat(f32::INFINITY), max: Vec3A::splat(f32::NEG_INFINITY) };
    #[inline(always)]
    fn grow(&mut self, min: Vec3A, max: Vec3A) {
        self.min = self.min.min(min);
        self.max = self.max.max(max);
    }
    #[inline(always)]
    fn grow_point(&mut self, p: Vec3A) {
        self.grow(p, p);
    }
    #[inline(always)]
    fn union(self, o: Bounds) -> Bounds {
        Bounds { min: self.min.min(o.min), max: self.max.max(o.max) }
    }
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let e = (self.max - self.min).max(Vec3A::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

#[derive(Clone, Copy)]
struct Bin {
    bounds: Bounds,
    count: u32,
}

impl Bin {
    const EMPTY: Bin = Bin { bounds: Bounds::EMPTY, count: 0 };
}

/// What the recursion needs besides the primitives.
struct Ctx {
    bins: usize,
    max_leaf: u32,
    c_trav: f32,
    c_isect: f32,
    max_depth: u32,
    parallel: bool,
    pad: Vec3A,
}

/// Split levels a subtree of `n` primitives needs at least when built with median splits:
/// `ceil(log2(ceil(n / max_leaf)))`.
fn levels_needed(n: usize, max_leaf: u32) -> u32 {
    let leaves = n.div_ceil(max_leaf as usize).max(1);
    leaves.next_power_of_two().trailing_zeros()
}

pub(super) fn build(triangles: &[Triangle], opts: &BuildOptions) -> Bvh {
    let n = triangles.len();
    if n == 0 {
        let nodes = vec![BvhNode::default()];
        return Bvh {
            records: packed::pack(&nodes),
            nodes,
            triangles: Vec::new(),
            perm: Vec::new(),
            depth: 0,
            pad: 0.0,
        };
    }
    assert!(n <= packed::LEAF_FIRST_MASK as usize + 1, "at most 2^27 triangles (a leaf link's 27 bits)");
    let max_leaf = opts.max_leaf_size.clamp(1, packed::MAX_LEAF_SIZE);
    let max_depth = opts.max_depth.min(MAX_DEPTH).max(levels_needed(n, max_leaf));
    assert!(
        max_depth <= MAX_DEPTH,
        "{n} triangles cannot fit in depth {MAX_DEPTH} with leaves of {max_leaf}"
    );

    let mut prims: Vec<PrimRef> = triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let [a, b, c] = t.p;
            PrimRef::new(a.min(b).min(c), a.max(b).max(c), i as u32)
        })
        .collect();
    let mut bounds = Bounds::EMPTY;
    let mut cbounds = Bounds::EMPTY;
    let mut max_abs = 0.0f32;
    for p in &prims {
        bounds.grow(p.min(), p.max());
        cbounds.grow_point(p.centroid2());
        for v in [p.min(), p.max()] {
            let m = v.abs().max_element();
            if m.is_finite() {
                max_abs = max_abs.max(m);
            }
        }
    }
    // 2^-18 of the largest coordinate (a few dozen ulps of it): see `slab`.
    let pad = (max_abs * (1.0 / 262_144.0)).max(f32::MIN_POSITIVE);

    let ctx = Ctx {
        bins: opts.bins.clamp(2, MAX_BINS),
        max_leaf,
        c_trav: opts.traversal_cost,
        c_isect: opts.intersection_cost,
        max_depth,
        parallel: opts.parallel,
        pad: Vec3A::splat(pad),
    };
    let mut nodes = Vec::with_capacity(2 * n.div_ceil(max_leaf as usize).max(1));
    nodes.push(BvhNode::default());
    let task = Task { first: 0, bounds, cbounds, depth: 0 };
    let depth = build_rec(&ctx, &mut prims, task, &mut nodes, 0, &mut Scratch::new());
    nodes.shrink_to_fit();

    let perm: Vec<u32> = prims.iter().map(|p| p.idx()).collect();
    let tris = perm.iter().map(|&i| GpuTriangle::new(&triangles[i as usize])).collect();
    Bvh { records: packed::pack(&nodes), nodes, triangles: tris, perm, depth, pad }
}

fn make_node(ctx: &Ctx, b: &Bounds, left_or_first: u32, count: u32) -> BvhNode {
    let min = b.min - ctx.pad;
    let max = b.max + ctx.pad;
    BvhNode { min: min.to_array(), left_or_first, max: max.to_array(), count }
}

/// A subtree to build: its primitives' global offset, box, centroid box and depth.
#[derive(Clone, Copy)]
struct Task {
    first: u32,
    bounds: Bounds,
    cbounds: Bounds,
    depth: u32,
}

/// Builds the subtree of `task` over `prims` into `out[at]` and appends its descendants to
/// `out`. Returns the subtree's largest leaf depth (absolute).
fn build_rec(
    ctx: &Ctx,
    prims: &mut [PrimRef],
    task: Task,
    out: &mut Vec<BvhNode>,
    at: usize,
    scratch: &mut Scratch,
) -> u32 {
    let n = prims.len();
    let leaf = |out: &mut Vec<BvhNode>| {
        out[at] = make_node(ctx, &task.bounds, task.first, n as u32);
        task.depth
    };
    if n == 1 {
        return leaf(out);
    }
    let budget = ctx.max_depth - task.depth;
    let mut split = None;
    if let Some(s) = find_split(ctx, prims, &task.cbounds, scratch) {
        let area = task.bounds.half_area();
        let split_cost = ctx.c_trav + ctx.c_isect * s.cost / area;
        let leaf_cost = ctx.c_isect * n as f32;
        // A zero-area node gives a NaN split cost and so prefers the leaf.
        if n <= ctx.max_leaf as usize && (split_cost >= leaf_cost || split_cost.is_nan()) {
            return leaf(out);
        }
        let fits = |m: usize| levels_needed(m, ctx.max_leaf) < budget;
        if fits(s.left_count) && fits(n - s.left_count) {
            split = Some(s);
        }
    }
    if split.is_none() && n <= ctx.max_leaf as usize {
        return leaf(out);
    }
    let (mid, lb, rb) = match split {
        Some(s) => match apply_split(ctx, prims, &task.cbounds, &s, scratch) {
            // Cannot happen (binning and partitioning use the same formula); never emit an
            // empty child, which would read as an interior node.
            0 => median_split(prims, &task.cbounds),
            m if m == n => median_split(prims, &task.cbounds),
            m => (m, s.left_bounds, s.right_bounds),
        },
        None => median_split(prims, &task.cbounds),
    };
    let (lcb, rcb) = (centroid_bounds(&prims[..mid]), centroid_bounds(&prims[mid..]));

    let l = out.len();
    out.push(BvhNode::default());
    out.push(BvhNode::default());
    out[at] = make_node(ctx, &task.bounds, l as u32, 0);
    let (lp, rp) = prims.split_at_mut(mid);
    let depth = task.depth + 1;
    let lt = Task { first: task.first, bounds: lb, cbounds: lcb, depth };
    let rt = Task { first: task.first + mid as u32, bounds: rb, cbounds: rcb, depth };
    if ctx.parallel && n >= PARALLEL_MIN {
        let sub = |prims: &mut [PrimRef], t: Task| {
            let mut v = Vec::with_capacity(2 * prims.len().div_ceil(ctx.max_leaf as usize));
            v.push(BvhNode::default());
            let d = build_rec(ctx, prims, t, &mut v, 0, &mut Scratch::new());
            (d, v)
        };
        let ((ld, lnodes), (rd, rnodes)) = rayon::join(|| sub(lp, lt), || sub(rp, rt));
        // Each subtree's local node i >= 1 moves to `base + i - 1`.
        let relocate = |node: BvhNode, base: usize| -> BvhNode {
            if node.count == 0 {
                BvhNode { left_or_first: node.left_or_first - 1 + base as u32, ..node }
            } else {
                node
            }
        };
        let lbase = l + 2;
        let rbase = lbase + lnodes.len() - 1;
        out[l] = relocate(lnodes[0], lbase);
        out[l + 1] = relocate(rnodes[0], rbase);
        out.extend(lnodes[1..].iter().map(|&nd| relocate(nd, lbase)));
        out.extend(rnodes[1..].iter().map(|&nd| relocate(nd, rbase)));
        ld.max(rd)
    } else {
        let ld = build_rec(ctx, lp, lt, out, l, scratch);
        let rd = build_rec(ctx, rp, rt, out, l + 1, scratch);
        ld.max(rd)
    }
}

/// Nodes this small get an exact SAH sweep over their sorted centroids instead of bins.
const SWEEP_MAX: usize = 16;

struct Split {
    axis: usize,
    /// Binned: primitives in bins `< pos` go left. Swept: the first `pos` in sorted order.
    pos: usize,
    swept: bool,
    /// `A_L * N_L + A_R * N_R` (half areas).
    cost: f32,
    left_count: usize,
    left_bounds: Bounds,
    right_bounds: Bounds,
}

/// Per-task buffers, reused across nodes.
struct Scratch {
    bins: [[Bin; MAX_BINS]; 3],
    right_bounds: [Bounds; MAX_BINS],
    /// Sweep: primitive order along each axis.
    order: [[u8; SWEEP_MAX]; 3],
    tmp: [PrimRef; SWEEP_MAX],
}

impl Scratch {
    fn new() -> Box<Scratch> {
        let zero = PrimRef { min: Vec4::ZERO, max: Vec4::ZERO };
        Box::new(Scratch {
            bins: [[Bin::EMPTY; MAX_BINS]; 3],
            right_bounds: [Bounds::EMPTY; MAX_BINS],
            order: [[0; SWEEP_MAX]; 3],
            tmp: [zero; SWEEP_MAX],
        })
    }
}

/// Per-axis bin index scale; 0 on an axis whose centroid extent is zero (or not finite).
#[inline(always)]
fn bin_scale(ctx: &Ctx, cb: &Bounds) -> Vec3A {
    let e = cb.max - cb.min;
    let s = Vec3A::splat(ctx.bins as f32 * (1.0 - 1e-6)) / e;
    Vec3A::select(e.cmpgt(Vec3A::ZERO) & s.is_finite_mask(), s, Vec3A::ZERO)
}

/// Bin of a centroid coordinate; binning and partitioning use this same formula. `as`
/// saturates (NaN -> 0) and the `min` catches rounding up to `bins`.
#[inline(always)]
fn bin_of(c: f32, cmin: f32, scale: f32, bins: usize) -> usize {
    (((c - cmin) * scale) as usize).min(bins - 1)
}

fn find_split(ctx: &Ctx, prims: &[PrimRef], cb: &Bounds, scratch: &mut Scratch) -> Option<Split> {
    if prims.len() <= SWEEP_MAX { sweep_split(prims, scratch) } else { binned_split(ctx, prims, cb, scratch) }
}

fn binned_split(ctx: &Ctx, prims: &[PrimRef], cb: &Bounds, scratch: &mut Scratch) -> Option<Split> {
    let nb = ctx.bins;
    let scale = bin_scale(ctx, cb);
    if scale == Vec3A::ZERO {
        return None;
    }
    let Scratch { bins, right_bounds, .. } = scratch;
    for axis in bins.iter_mut() {
        axis[..nb].fill(Bin::EMPTY);
    }
    let (cmin, sc) = (cb.min.to_array(), scale.to_array());
    for p in prims {
        let (min, max) = (p.min(), p.max());
        let c = (min + max).to_array();
        for a in 0..3 {
            let bin = &mut bins[a][bin_of(c[a], cmin[a], sc[a], nb)];
            bin.bounds.grow(min, max);
            bin.count += 1;
        }
    }
    let mut best: Option<Split> = None;
    for (a, bins) in bins.iter().enumerate() {
        if sc[a] == 0.0 {
            continue;
        }
        let mut acc = Bounds::EMPTY;
        for i in (1..nb).rev() {
            acc = acc.union(bins[i].bounds);
            right_bounds[i] = acc;
        }
        let mut left = Bounds::EMPTY;
        let mut left_count = 0usize;
        for i in 1..nb {
            left = left.union(bins[i - 1].bounds);
            left_count += bins[i - 1].count as usize;
            let right_count = prims.len() - left_count;
            if left_count == 0 || right_count == 0 {
                continue;
            }
            let cost =
                left.half_area() * left_count as f32 + right_bounds[i].half_area() * right_count as f32;
            if best.as_ref().is_none_or(|b| cost < b.cost) {
                best = Some(Split {
                    axis: a,
                    pos: i,
                    swept: false,
                    cost,
                    left_count,
                    left_bounds: left,
                    right_bounds: right_bounds[i],
                });
            }
        }
    }
    best
}

/// Exact SAH over every split position of the centroids sorted along each axis.
fn sweep_split(prims: &[PrimRef], scratch: &mut Scratch) -> Option<Split> {
    let n = prims.len();
    let mut best: Option<Split> = None;
    let mut right = [Bounds::EMPTY; SWEEP_MAX];
    for a in 0..3 {
        // Sort (centroid, index) pairs packed into integers: the f32 mapped to an unsigned
        // key of the same total order, the index below it as the tie-break.
        let mut keys = [0u64; SWEEP_MAX];
        for (i, k) in keys[..n].iter_mut().enumerate() {
            let b = prims[i].centroid2()[a].to_bits();
            let ordered = if b >> 31 == 1 { !b } else { b | 0x8000_0000 };
            *k = (ordered as u64) << 8 | i as u64;
        }
        keys[..n].sort_unstable();
        let order = &mut scratch.order[a][..n];
        for (o, k) in order.iter_mut().zip(&keys[..n]) {
            *o = *k as u8;
        }
        let mut acc = Bounds::EMPTY;
        for i in (1..n).rev() {
            let p = &prims[order[i] as usize];
            acc.grow(p.min(), p.max());
            right[i] = acc;
        }
        let mut left = Bounds::EMPTY;
        for i in 1..n {
            let p = &prims[order[i - 1] as usize];
            left.grow(p.min(), p.max());
            let cost = left.half_area() * i as f32 + right[i].half_area() * (n - i) as f32;
            if best.as_ref().is_none_or(|b| cost < b.cost) {
                best = Some(Split {
                    axis: a,
                    pos: i,
                    swept: true,
                    cost,
                    left_count: i,
                    left_bounds: left,
                    right_bounds: right[i],
                });
            }
        }
    }
    best
}

/// Reorders `prims` so that the split's left side comes first; returns its size.
fn apply_split(ctx: &Ctx, prims: &mut [PrimRef], cb: &Bounds, s: &Split, scratch: &mut Scratch) -> usize {
    if s.swept {
        let n = prims.len();
        let order = &scratch.order[s.axis][..n];
        for (t, &o) in scratch.tmp.iter_mut().zip(order) {
            *t = prims[o as usize];
        }
        prims.copy_from_slice(&scratch.tmp[..n]);
        return s.pos;
    }
    let a = s.axis;
    let (cmin, scale) = (cb.min[a], bin_scale(ctx, cb)[a]);
    let mut i = 0;
    let mut j = prims.len();
    while i < j {
        if bin_of(prims[i].centroid2()[a], cmin, scale, ctx.bins) < s.pos {
            i += 1;
        } else {
            j -= 1;
            prims.swap(i, j);
        }
    }
    debug_assert_eq!(i, s.left_count);
    i
}

fn centroid_bounds(prims: &[PrimRef]) -> Bounds {
    let mut c = Bounds::EMPTY;
    for p in prims {
        c.grow_point(p.centroid2());
    }
    c
}

/// Splits at the centroid median of the widest centroid axis: the left half gets `ceil(n / 2)`,
/// which needs exactly one level fewer than `n` (the depth bound's fallback).
fn median_split(prims: &mut [PrimRef], cb: &Bounds) -> (usize, Bounds, Bounds) {
    let e = (cb.max - cb.min).to_array();
    let axis = if e[0] >= e[1] && e[0] >= e[2] {
        0
    } else if e[1] >= e[2] {
        1
    } else {
        2
    };
    let mid = prims.len().div_ceil(2);
    prims.select_nth_unstable_by(mid - 1, |a, b| a.centroid2()[axis].total_cmp(&b.centroid2()[axis]));
    let bounds = |ps: &[PrimRef]| {
        let mut b = Bounds::EMPTY;
        for p in ps {
            b.grow(p.min(), p.max());
        }
        b
    };
    (mid, bounds(&prims[..mid]), bounds(&prims[mid..]))
}
