//! A binary BVH over world-space triangles: binned-SAH build on the CPU into flat f32 nodes,
//! the packed layout the GPU traverses ([`packed`]: both children of a node in one 32-byte
//! record, boxes in f16), and a CPU traversal of that layout that is the Rust twin of the
//! WGSL one.
//!
//! # Builder
//!
//! Hand-written binned SAH (32 bins, exact sweep below 17 triangles, leaves of up to 4,
//! parallel over subtrees). `obvhs` 0.4 (PLOC + reinsertion + SAH leaf collapse) was measured
//! against it with the same SAH metric (`cargo bench -p tracer --features obvhs-compare
//! --bench obvhs_compare`): its trees cost 5% more on `underwater.glb` and 2.4-4.5x more on
//! `cornell-wall.glb` (large wall triangles), at most about 2x faster to build, so it is not
//! used.
//!
//! # Layout
//!
//! The builder's nodes ([`BvhNode`], [`Bvh::nodes`]) are what the SAH, the statistics and the
//! structure tests read; the GPU gets [`Bvh::records`], whose layout [`packed`] describes,
//! and the triangles, shared with WGSL:
//!
//! ```wgsl
//! struct GpuTriangle {        // 48 bytes, align 16 (= 3 x vec4f)
//!     v0: vec3f,              // offset  0
//!     material: u32,          // offset 12
//!     v1: vec3f,              // offset 16
//!     light_pdf: u32,         // offset 28 (f32 bits)
//!     v2: vec3f,              // offset 32
//!     pad1: u32,              // offset 44 (0)
//! }
//! ```
//!
//! * Node 0 is the root. `count == 0`: interior node whose two children are the sibling pair
//!   `nodes[left_or_first]` and `nodes[left_or_first + 1]` (always `left_or_first >= 1`);
//!   `count > 0`: leaf holding triangles `left_or_first .. left_or_first + count` of the
//!   reordered triangle array.
//! * The one exception is the empty BVH (no triangles): a single node with `count == 0` and
//!   `left_or_first == 0`; traversal checks for it before anything else.
//! * Nodes are in depth-first order (each sibling pair is followed by the left child's
//!   subtree, then the right child's), triangles in leaf order, `perm[i]` is the original
//!   index of reordered triangle `i`.
//! * Node boxes are the tight boxes padded outward by [`Bvh::pad`] (2^-18 of the largest
//!   absolute coordinate), so that no triangle touches its box's faces; see [`slab`].
//!
//! # Traversal (identical in Rust and WGSL)
//!
//! See [`Bvh::intersect`]: the children's boxes are tested at the parent (one record), the
//! nearer hit child is visited next and the farther one's link pushed onto a fixed-size stack
//! ([`STACK_SIZE`]); the builder guarantees every leaf's depth is at most
//! [`MAX_DEPTH`] <= [`STACK_SIZE`], which bounds the stack. Triangles use the watertight test
//! of Woop, Benthin and Wald 2013 ([`intersect_triangle`]), boxes a conservative slab test
//! ([`slab`]).

mod build;
pub mod packed;
mod traverse;

pub use build::BuildOptions;
pub use packed::{BoxSpace, BvhChild, BvhPair};
pub use traverse::{
    BoxRay, DIR_EPS, NO_HIT, Ray, SLAB_EXIT_SCALE, diff_of_products, intersect_triangle, slab,
};

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use scene::Triangle;

/// Largest leaf depth the builder produces (root = depth 0). Subtrees whose SAH splits would
/// exceed it are split at the object median instead, which needs `ceil(log2(n / leaf))` more
/// levels, so the bound always holds (for fewer than `4 * 2^32` triangles).
pub const MAX_DEPTH: u32 = 32;

/// Entries in the traversal stack (Rust and WGSL). With near-first traversal the stack holds at
/// most one far sibling per level of the current path, so `MAX_DEPTH` entries always suffice.
pub const STACK_SIZE: usize = MAX_DEPTH as usize;

/// A node as the builder writes it (32 bytes; the GPU reads [`BvhPair`] records instead). See
/// the module docs for the encoding.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BvhNode {
    pub min: [f32; 3],
    /// Interior: index of the left child (right child = left + 1). Leaf: first triangle.
    pub left_or_first: u32,
    pub max: [f32; 3],
    /// 0 for an interior node, else the number of triangles in the leaf.
    pub count: u32,
}

impl BvhNode {
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
    pub fn min(&self) -> Vec3 {
        Vec3::from_array(self.min)
    }
    pub fn max(&self) -> Vec3 {
        Vec3::from_array(self.max)
    }
}

/// One triangle in BVH order, as three `vec4f` (48 bytes): the vertices in `xyz`, the
/// material index in `v0`'s `w`, the next-event pdf's bits in `v1`'s `w`, zero in `v2`'s.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    pub material: u32,
    pub v1: [f32; 3],
    /// The bits of the next-event area density of this triangle (WGSL `light_pdf`): 0 here,
    /// set for emitters by [`SceneData::new`](crate::gpu_scene::SceneData::new).
    pub light_pdf: u32,
    pub v2: [f32; 3],
    pub pad1: u32,
}

impl GpuTriangle {
    pub fn new(t: &Triangle) -> Self {
        GpuTriangle {
            v0: t.p[0].to_array(),
            material: t.material,
            v1: t.p[1].to_array(),
            light_pdf: 0,
            v2: t.p[2].to_array(),
            pad1: 0,
        }
    }
    pub fn vertices(&self) -> [Vec3; 3] {
        [Vec3::from_array(self.v0), Vec3::from_array(self.v1), Vec3::from_array(self.v2)]
    }
}

/// The nearest hit of a ray: `o + t * d` lies on triangle `prim` (an index into the input,
/// not the reordered array) at barycentrics `p = (1 - u - v) * p0 + u * p1 + v * p2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
}

/// Summary numbers of a built BVH.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhStats {
    pub nodes: usize,
    pub leaves: usize,
    pub triangles: usize,
    /// Largest leaf depth (root = 0).
    pub depth: u32,
    pub max_leaf_size: u32,
    /// SAH cost with traversal cost 1 and intersection cost 1 (see [`Bvh::sah_cost`]).
    pub sah: f32,
}

/// A built BVH: flat nodes, triangles in BVH order and the permutation back to the input.
#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<BvhNode>,
    records: Vec<BvhPair>,
    triangles: Vec<GpuTriangle>,
    perm: Vec<u32>,
    depth: u32,
    pad: f32,
}

impl Bvh {
    /// Builds with [`BuildOptions::default`].
    pub fn build(triangles: &[Triangle]) -> Bvh {
        Self::build_with(triangles, &BuildOptions::default())
    }

    /// Builds over `triangles` (any count, including zero; degenerate and non-finite
    /// triangles are kept and simply never hit, or hit wherever the test says).
    pub fn build_with(triangles: &[Triangle], opts: &BuildOptions) -> Bvh {
        build::build(triangles, opts)
    }

    /// Flat nodes, root first. Never empty.
    pub fn nodes(&self) -> &[BvhNode] {
        &self.nodes
    }
    /// The nodes as the GPU (and [`Bvh::intersect`]) traverses them: header and root first,
    /// then one record per interior node ([`packed`]).
    pub fn records(&self) -> &[BvhPair] {
        &self.records
    }
    /// Triangles in BVH (leaf) order.
    pub fn triangles(&self) -> &[GpuTriangle] {
        &self.triangles
    }
    /// `perm[i]`: the input index of `triangles()[i]`. Reorder per-triangle data with it.
    pub fn perm(&self) -> &[u32] {
        &self.perm
    }
    /// Largest leaf depth (root = 0); at most [`MAX_DEPTH`].
    pub fn depth(&self) -> u32 {
        self.depth
    }
    /// Outward padding added to every node box (world units).
    pub fn pad(&self) -> f32 {
        self.pad
    }
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Surface-area-heuristic cost of the tree: `(c_trav * sum_interior A(n) + c_isect *
    /// sum_leaves count(n) * A(n)) / A(root)`, with `A` the (padded) box surface area.
    pub fn sah_cost(&self, c_trav: f32, c_isect: f32) -> f32 {
        sah_cost(self.nodes.iter().map(|n| (n.min(), n.max(), n.count)), c_trav, c_isect)
    }

    pub fn stats(&self) -> BvhStats {
        let leaves = self.nodes.iter().filter(|n| n.is_leaf()).count();
        BvhStats {
            nodes: self.nodes.len(),
            leaves,
            triangles: self.triangles.len(),
            depth: self.depth,
            max_leaf_size: self.nodes.iter().map(|n| n.count).max().unwrap_or(0),
            sah: self.sah_cost(1.0, 1.0),
        }
    }
}

/// SAH cost of any node list given as `(min, max, count)` with `count == 0` for interior nodes
/// and the root first (also used to rate other builders' trees with the same metric).
pub fn sah_cost(nodes: impl IntoIterator<Item = (Vec3, Vec3, u32)>, c_trav: f32, c_isect: f32) -> f32 {
    let half_area = |min: Vec3, max: Vec3| {
        let e = (max - min).max(Vec3::ZERO);
        (e.x * e.y + e.y * e.z + e.z * e.x) as f64
    };
    let mut it = nodes.into_iter().peekable();
    let Some(&(rmin, rmax, _)) = it.peek() else {
        return 0.0;
    };
    let root = half_area(rmin, rmax);
    if root <= 0.0 {
        return 0.0;
    }
    let mut cost = 0.0f64;
    for (min, max, count) in it {
        let a = half_area(min, max);
        cost += if count == 0 { c_trav as f64 * a } else { c_isect as f64 * count as f64 * a };
    }
    (cost / root) as f32
}
