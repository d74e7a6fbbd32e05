//! The layout the GPU traverses: each interior node's two children, boxes in f16, in one
//! 32-byte record.
//!
//! # Why
//!
//! On lavapipe the traversal's cost is its loads, about the same per 32-bit word whatever the
//! arithmetic around them (ARCHITECTURE § 4). With the builder's f32 nodes an inner step
//! loaded 14 words: the node's child index and count, then both children's boxes. Here a step
//! loads one record of 8 words, both children's boxes and links, and the link says whether
//! the child is a leaf and where its triangles are, so nothing is loaded again.
//!
//! # Layout (shared with WGSL)
//!
//! ```wgsl
//! struct BvhChild {   // 16 bytes, align 16
//!     bounds: vec3u,  // f16 pairs: (min.x, min.y), (min.z, max.x), (max.y, max.z)
//!     link: u32,
//! }
//! struct BvhPair {    // 32 bytes
//!     a: BvhChild,
//!     b: BvhChild,
//! }
//! ```
//!
//! * Record 0 is the header: `a` holds the [`BoxSpace`] (origin's f32 bits in `bounds`, scale's
//!   in `link`), `b` the root. Record `k >= 1` holds the two children of one interior node.
//! * A link with [`LEAF_BIT`] clear is the record index of the child's own two children; with
//!   it set, the child is a leaf of `(link >> LEAF_COUNT_SHIFT) & 15` triangles starting at
//!   `link & LEAF_FIRST_MASK` in the reordered triangle array. An empty BVH's root is a leaf
//!   of no triangles.
//! * Boxes are in box space, `(p - origin) * scale` with a power-of-two scale that puts the
//!   scene in `[-2^14, 2^14]`, each bound rounded outward to the f16 grid of normal numbers
//!   (subnormals are avoided, so no device's flush-to-zero can shrink a box), so every
//!   decoded box contains the builder's padded f32 box. Decoding is exact (f16 to f32), so the
//!   Rust twin and WGSL test the same boxes and visit the same nodes in the same order.
//!
//! # Precision
//!
//! An f16 bound is within 2^-10 relative of its value, so a box near the scene's edge grows
//! by at most 2^-10 of the scene's half extent (16 box-space units), and boxes near the
//! origin far less. The ray's box-space origin `(o - origin) * scale` is rounded once; the
//! part of that error that scales with the distance to the box is far inside the slack of
//! [`SLAB_EXIT_SCALE`](super::SLAB_EXIT_SCALE), and the rest (2^-24 of the scene's extent)
//! far inside the builder's padding of 2^-18 of the largest coordinate, which lies between
//! every triangle and its box's faces.

use super::BvhNode;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use half::f16;

/// Set in a link that points at a leaf.
pub const LEAF_BIT: u32 = 1 << 31;
/// A leaf link's triangle count sits in bits 27..31.
pub const LEAF_COUNT_SHIFT: u32 = 27;
/// A leaf link's first triangle: the low 27 bits (at most 2^27 triangles).
pub const LEAF_FIRST_MASK: u32 = (1 << LEAF_COUNT_SHIFT) - 1;
/// The largest leaf a link can describe (4 bits of count).
pub const MAX_LEAF_SIZE: u32 = 15;
/// Box space spans `[-BOX_SPAN, BOX_SPAN]`: a quarter of f16's range, so rounding outward
/// never overflows.
pub const BOX_SPAN: f64 = 16384.0;

/// One child as the GPU reads it. See the module docs.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct BvhChild {
    pub bounds: [u32; 3],
    pub link: u32,
}

/// A record: two children (or, at index 0, the header and the root).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct BvhPair {
    pub a: BvhChild,
    pub b: BvhChild,
}

/// The map from world to box space: `(p - origin) * scale`, `scale` a power of two.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxSpace {
    pub origin: Vec3,
    pub scale: f32,
}

impl BoxSpace {
    /// The centre of the finite parts of the nodes' boxes, and the largest power of two that
    /// maps them into `[-BOX_SPAN, BOX_SPAN]` (between 2^-64 and 2^64; non-finite bounds,
    /// from non-finite triangles, are left out and encode as f16's extremes).
    pub fn enclosing(nodes: &[BvhNode]) -> BoxSpace {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for n in nodes.iter().filter(|n| n.is_leaf()) {
            for a in 0..3 {
                for v in [n.min[a], n.max[a]].into_iter().filter(|v| v.is_finite()) {
                    lo[a] = lo[a].min(v as f64);
                    hi[a] = hi[a].max(v as f64);
                }
            }
        }
        let mid = |a: usize| if lo[a] <= hi[a] { (0.5 * (lo[a] + hi[a])) as f32 } else { 0.0 };
        let origin = Vec3::new(mid(0), mid(1), mid(2));
        let half = (0..3)
            .filter(|&a| lo[a] <= hi[a])
            .map(|a| (hi[a] - origin[a] as f64).max(origin[a] as f64 - lo[a]))
            .fold(0.0f64, f64::max);
        let exp = if half > 0.0 { (BOX_SPAN / half).log2().floor().clamp(-64.0, 64.0) as i32 } else { 0 };
        BoxSpace { origin, scale: 2f32.powi(exp) }
    }

    /// A world coordinate of axis `a` in box space, in f64 (exact but for the subtraction's
    /// last bits when `p` and `origin` differ by more than 2^29 in magnitude).
    fn coordinate(self, a: usize, p: f32) -> f64 {
        (p as f64 - self.origin[a] as f64) * self.scale as f64
    }
}

/// The largest f16 that is zero or normal and at most `x` (f16's lowest for NaN or anything
/// below it).
fn f16_at_most(x: f64) -> f16 {
    if x.is_nan() || x <= f16::MIN.to_f64() {
        return f16::MIN;
    }
    if x >= f16::MAX.to_f64() {
        return f16::MAX;
    }
    let mut h = f16::from_f64(x);
    if h.to_f64() > x {
        h = next_down(h);
    }
    if is_subnormal(h) {
        h = if h.is_sign_positive() { f16::ZERO } else { -f16::MIN_POSITIVE };
    }
    h
}

fn is_subnormal(h: f16) -> bool {
    h.to_bits() & 0x7c00 == 0 && h.to_bits() & 0x03ff != 0
}

/// The smallest f16 that is zero or normal and at least `x`.
fn f16_at_least(x: f64) -> f16 {
    -f16_at_most(-x)
}

/// The next f16 toward -infinity (`h` finite, not f16's lowest).
fn next_down(h: f16) -> f16 {
    let b = h.to_bits();
    if b & 0x7fff == 0 {
        f16::from_bits(0x8001)
    } else if b & 0x8000 == 0 {
        f16::from_bits(b - 1)
    } else {
        f16::from_bits(b + 1)
    }
}

fn pack_halves(lo: f16, hi: f16) -> u32 {
    lo.to_bits() as u32 | (hi.to_bits() as u32) << 16
}

fn half_at(word: u32, high: bool) -> f32 {
    f16::from_bits(if high { (word >> 16) as u16 } else { word as u16 }).to_f32()
}

/// A node's box in box space, rounded outward to f16, as the three words WGSL unpacks.
fn encode_bounds(space: &BoxSpace, n: &BvhNode) -> [u32; 3] {
    let lo = |a| f16_at_most(space.coordinate(a, n.min[a]));
    let hi = |a| f16_at_least(space.coordinate(a, n.max[a]));
    [pack_halves(lo(0), lo(1)), pack_halves(lo(2), hi(0)), pack_halves(hi(1), hi(2))]
}

/// The box a child's three words hold, in box space (what WGSL's `unpack2x16float` gives).
pub fn decode_bounds(bounds: [u32; 3]) -> (Vec3, Vec3) {
    let [w0, w1, w2] = bounds;
    let min = Vec3::new(half_at(w0, false), half_at(w0, true), half_at(w1, false));
    let max = Vec3::new(half_at(w1, true), half_at(w2, false), half_at(w2, true));
    (min, max)
}

/// The link of a leaf of `count` triangles from `first`.
pub fn leaf_link(first: u32, count: u32) -> u32 {
    assert!(
        count <= MAX_LEAF_SIZE && first <= LEAF_FIRST_MASK,
        "leaf ({first}, {count}) does not fit a link"
    );
    LEAF_BIT | count << LEAF_COUNT_SHIFT | first
}

/// `Some((first, count))` for a leaf link, `None` for a record index.
pub fn leaf_of(link: u32) -> Option<(u32, u32)> {
    (link & LEAF_BIT != 0).then_some((link & LEAF_FIRST_MASK, (link >> LEAF_COUNT_SHIFT) & MAX_LEAF_SIZE))
}

/// The records of the builder's depth-first f32 nodes: the interior node whose children sit
/// at `nodes[l], nodes[l + 1]` (`l` odd: the root is alone at 0, pairs follow) becomes record
/// `(l + 1) / 2`.
pub fn pack(nodes: &[BvhNode]) -> Vec<BvhPair> {
    let space = BoxSpace::enclosing(nodes);
    let header = BvhChild {
        bounds: [space.origin.x.to_bits(), space.origin.y.to_bits(), space.origin.z.to_bits()],
        link: space.scale.to_bits(),
    };
    let root = &nodes[0];
    if root.count == 0 && root.left_or_first == 0 {
        let empty = BvhChild { bounds: [0; 3], link: leaf_link(0, 0) };
        return vec![BvhPair { a: header, b: empty }];
    }
    let child = |n: &BvhNode| {
        let link =
            if n.is_leaf() { leaf_link(n.left_or_first, n.count) } else { n.left_or_first.div_ceil(2) };
        BvhChild { bounds: encode_bounds(&space, n), link }
    };
    let mut records = vec![BvhPair::default(); 1 + nodes.len() / 2];
    records[0] = BvhPair { a: header, b: child(root) };
    for n in nodes.iter().filter(|n| !n.is_leaf()) {
        let l = n.left_or_first as usize;
        assert!(l % 2 == 1, "sibling pairs start at odd indices");
        records[l.div_ceil(2)] = BvhPair { a: child(&nodes[l]), b: child(&nodes[l + 1]) };
    }
    records
}

/// The header's box space.
pub fn box_space(records: &[BvhPair]) -> BoxSpace {
    let h = records[0].a;
    BoxSpace { origin: Vec3::from_array(h.bounds.map(f32::from_bits)), scale: f32::from_bits(h.link) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directed_rounding_brackets_its_input_on_normal_halves() {
        for &x in &[0.0, 1e-9, -1e-9, 0.1, -0.1, 1.0, 3.3, -2.6, 1000.3, -16383.7, 6.1e-5, 7e-5] {
            let (lo, hi) = (f16_at_most(x), f16_at_least(x));
            assert!(lo.to_f64() <= x && x <= hi.to_f64(), "{x}: {lo} .. {hi}");
            assert!(!is_subnormal(lo) && !is_subnormal(hi), "{x}: {lo} .. {hi}");
            // Tight: the bracket is at most one step of the normal grid (or the flushed range).
            let step = (x.abs() * 2f64.powi(-10)).max(f16::MIN_POSITIVE.to_f64());
            assert!(hi.to_f64() - lo.to_f64() <= step, "{x}: {lo} .. {hi}");
        }
        assert_eq!(f16_at_most(f64::NAN), f16::MIN);
        assert_eq!(f16_at_least(f64::NAN), f16::MAX);
        assert_eq!(f16_at_most(1.0), f16::ONE);
        assert_eq!(f16_at_least(1.0), f16::ONE);
    }

    #[test]
    fn leaf_links_round_trip() {
        for (first, count) in [(0, 0), (0, 1), (5, 4), (LEAF_FIRST_MASK, MAX_LEAF_SIZE)] {
            assert_eq!(leaf_of(leaf_link(first, count)), Some((first, count)));
        }
        assert_eq!(leaf_of(7), None);
    }
}
