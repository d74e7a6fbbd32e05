//! Exact triangle / box overlap by the separating axis theorem (Akenine-Möller 2001).
//!
//! Both shapes are closed: touching is overlap, so a triangle lying in a voxel face overlaps
//! both voxels sharing the face. A triangle and a box are disjoint exactly when one of 13 axes
//! separates them strictly: the 3 box normals, the triangle normal, and the 9 cross products of
//! a triangle edge with a box axis. Each test is the sign of a polynomial in coordinate
//! differences, evaluated exactly by [`crate::exact`], so there is no epsilon and no case where
//! rounding decides.
//!
//! Degenerate triangles need no special path: the axes that vanish (the normal of a zero-area
//! triangle, the cross products of a zero-length edge or of an edge parallel to a box axis)
//! are skipped, and what remains is the complete axis set for a segment (box normals and
//! direction x box axes) or a point (box normals).

use glam::Vec3;
use scene::Aabb;

use crate::exact::{det2, orient3d};

/// Whether the closed triangle `tri` and the closed box `b` share a point. `false` for
/// non-finite input and for an empty box (`min > max` on some axis).
pub fn triangle_box_overlap(tri: &[Vec3; 3], b: &Aabb) -> bool {
    if !(tri.iter().all(|v| v.is_finite()) && b.min.is_finite() && b.max.is_finite()) || b.is_empty() {
        return false;
    }
    let p: [[f64; 3]; 3] = tri.map(|v| v.to_array().map(f64::from));
    let lo = b.min.to_array().map(f64::from);
    let hi = b.max.to_array().map(f64::from);

    // Box normals: the bounding boxes must overlap.
    for k in 0..3 {
        let mn = p[0][k].min(p[1][k]).min(p[2][k]);
        let mx = p[0][k].max(p[1][k]).max(p[2][k]);
        if mn > hi[k] || mx < lo[k] {
            return false;
        }
    }
    // A vertex inside settles it (and is the common case for small triangles).
    if p.iter().any(|v| (0..3).all(|k| lo[k] <= v[k] && v[k] <= hi[k])) {
        return true;
    }

    // Triangle normal n = (p1 - p0) x (p2 - p0): the box must reach the plane.
    let n: [i32; 3] = std::array::from_fn(|k| {
        let (l, m) = ((k + 1) % 3, (k + 2) % 3);
        det2(p[1][l], p[0][l], p[2][m], p[0][m], p[1][m], p[0][m], p[2][l], p[0][l])
    });
    if n != [0; 3] {
        // Corners where n . x is smallest and largest.
        let cmin: [f64; 3] = std::array::from_fn(|k| if n[k] > 0 { lo[k] } else { hi[k] });
        let cmax: [f64; 3] = std::array::from_fn(|k| if n[k] > 0 { hi[k] } else { lo[k] });
        if orient3d(p[0], p[1], p[2], cmin) > 0 || orient3d(p[0], p[1], p[2], cmax) < 0 {
            return false;
        }
    }

    // Edge e = pb - pa crossed with box axis j. For a = e x u_j and any w,
    // a . w = (w x e)_j = w_k e_l - w_l e_k with (j, k, l) cyclic.
    for (ia, ib, ic) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
        let (pa, pb, pc) = (p[ia], p[ib], p[ic]);
        for j in 0..3 {
            let (k, l) = ((j + 1) % 3, (j + 2) % 3);
            let (ek, el) = (sign(pb[k] - pa[k]), sign(pb[l] - pa[l]));
            if ek == 0 && el == 0 {
                continue;
            }
            // a has components a_k = e_l, a_l = -e_k; pick the box corners extreme along a.
            let (mut cmin, mut cmax) = ([0.0; 2], [0.0; 2]);
            (cmin[0], cmax[0]) = if el > 0 { (lo[k], hi[k]) } else { (hi[k], lo[k]) };
            (cmin[1], cmax[1]) = if ek > 0 { (hi[l], lo[l]) } else { (lo[l], hi[l]) };
            // a . (c - v): pa and pb project alike, so the triangle's range is {pa, pc}.
            let proj = |c: [f64; 2], v: [f64; 3]| det2(c[0], v[k], pb[l], pa[l], c[1], v[l], pb[k], pa[k]);
            if proj(cmin, pa) > 0 && proj(cmin, pc) > 0 {
                return false;
            }
            if proj(cmax, pa) < 0 && proj(cmax, pc) < 0 {
                return false;
            }
        }
    }
    true
}

/// Sign of a difference of two f32 values held in f64 (exact: the difference is representable
/// unless the exponents are far apart, and even then its sign is right).
fn sign(x: f64) -> i32 {
    (x > 0.0) as i32 - (x < 0.0) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Aabb {
        Aabb::new(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn touching_counts() {
        let b = unit();
        // Lies in the face z = 1.
        let t = [Vec3::new(0.2, 0.2, 1.0), Vec3::new(0.8, 0.2, 1.0), Vec3::new(0.2, 0.8, 1.0)];
        assert!(triangle_box_overlap(&t, &b));
        // Touches only the corner (1, 1, 1) with a vertex.
        let t = [Vec3::ONE, Vec3::new(2.0, 1.0, 1.0), Vec3::new(1.0, 2.0, 3.0)];
        assert!(triangle_box_overlap(&t, &b));
        // Its edge crosses the box edge x = 1, y = 1 at z = 0.5, no vertex inside.
        let t = [Vec3::new(2.0, 0.0, 0.5), Vec3::new(0.0, 2.0, 0.5), Vec3::new(2.0, 2.0, 0.5)];
        assert!(triangle_box_overlap(&t, &b));
        // Nudged away by one f32 ulp it misses.
        let d = f32::from_bits(2.0f32.to_bits() + 1);
        let t = [Vec3::new(d, 0.0, 0.5), Vec3::new(0.0, d, 0.5), Vec3::new(d, d, 0.5)];
        assert!(!triangle_box_overlap(&t, &b));
    }

    #[test]
    fn plane_separates_what_bounding_boxes_do_not() {
        // Tilted triangle cutting off the corner (1, 1, 1) at distance: x + y + z = 3.2.
        let t = [Vec3::new(3.2, 0.0, 0.0), Vec3::new(0.0, 3.2, 0.0), Vec3::new(0.0, 0.0, 3.2)];
        assert!(!triangle_box_overlap(&t, &unit()));
        // x + y + z = 3 passes through the corner exactly.
        let t = [Vec3::new(3.0, 0.0, 0.0), Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.0, 0.0, 3.0)];
        assert!(triangle_box_overlap(&t, &unit()));
    }

    #[test]
    fn degenerate_and_invalid() {
        let b = unit();
        let seg = |a: Vec3, c: Vec3| [a, c, 0.5 * (a + c)];
        // Segment through the box with no endpoint inside.
        assert!(triangle_box_overlap(&seg(Vec3::new(-1.0, 0.5, 0.5), Vec3::new(2.0, 0.5, 0.5)), &b));
        // Segment passing the edge x = 1, y = 1 exactly, and just beside it.
        assert!(triangle_box_overlap(&seg(Vec3::new(2.0, 0.0, 0.5), Vec3::new(0.0, 2.0, 0.5)), &b));
        assert!(!triangle_box_overlap(&seg(Vec3::new(2.0, 0.25, 0.5), Vec3::new(0.25, 2.0, 0.5)), &b));
        // Diagonal segment whose bounding box overlaps the box but which misses it.
        assert!(!triangle_box_overlap(&seg(Vec3::new(0.5, -1.0, 0.5), Vec3::new(2.0, 0.5, 0.5)), &b));
        // Points.
        assert!(triangle_box_overlap(&[Vec3::ONE; 3], &b));
        assert!(!triangle_box_overlap(&[Vec3::new(1.0, 1.0, 1.0 + 1e-7); 3], &b));
        // Non-finite and empty.
        let t = [Vec3::ZERO, Vec3::X, Vec3::new(f32::NAN, 0.0, 0.0)];
        assert!(!triangle_box_overlap(&t, &b));
        assert!(!triangle_box_overlap(&[Vec3::ZERO, Vec3::X, Vec3::Y], &Aabb::EMPTY));
    }
}
