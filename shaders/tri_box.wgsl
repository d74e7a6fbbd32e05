// Triangle / axis-aligned box overlap by the separating axis theorem
// (Akenine-Möller 2001): the GPU twin of `voxel::triangle_box_overlap`
// (crates/voxel/src/overlap.rs), written the same way test for test, in the
// precision `tb_real`: f32 as written here, f64 where the device has
// SHADER_F64 (the Rust side swaps the `alias tb_real` line below, see
// `guide::voxelize::Precision`).
//
// Both shapes are closed (touching is overlap). The box-normal tests and the
// "vertex inside" test are comparisons of the inputs, so they are exact; so is
// every test of an axis-aligned triangle or edge, because the differences that
// make up their products are then exactly zero and the others keep their sign.
// The remaining tests are polynomials whose sign can differ from the exact one
// only when a box corner lies within a rounding error of the separating plane,
// i.e. the triangle (nearly) touches the box there. In f64 the coordinate
// differences are exact and each product of two of them too, so that error is
// ~1e-16 relative; in f32 it is ~1e-7 relative, but the normal of a sliver
// with a tiny angle is then only known to eps / sin(angle).
//
// TRI_BOX_NORMAL_EPS: a triangle normal shorter than this fraction of
// |e1| |e2| (the sine of the angle between the edges) is rounding noise: the
// plane test is skipped and the triangle is treated like the segment it nearly
// is (the remaining axes are the complete set for a segment). Its width is
// then below this fraction of its edge lengths, which bounds the error.
alias tb_real = f32; const TRI_BOX_NORMAL_EPS: tb_real = 1e-6;

alias tb_vec3 = vec3<tb_real>;

fn tri_box_sign(x: tb_real) -> i32 {
    return select(0, 1, x > 0.0) - select(0, 1, x < 0.0);
}

fn tri_box_inside(p: tb_vec3, lo: tb_vec3, hi: tb_vec3) -> bool {
    return all(lo <= p) && all(p <= hi);
}

// Edge pb - pa crossed with box axis j; pc is the third vertex. False when that
// axis separates the triangle from the box.
fn tri_box_edge_axis(pa: tb_vec3, pb: tb_vec3, pc: tb_vec3, lo: tb_vec3, hi: tb_vec3, j: u32) -> bool {
    let k = (j + 1u) % 3u;
    let l = (j + 2u) % 3u;
    let ek = tri_box_sign(pb[k] - pa[k]);
    let el = tri_box_sign(pb[l] - pa[l]);
    if (ek == 0 && el == 0) {
        return true;
    }
    // The axis has components a_k = e_l, a_l = -e_k; box corners extreme along it.
    let cmin0 = select(hi[k], lo[k], el > 0);
    let cmax0 = select(lo[k], hi[k], el > 0);
    let cmin1 = select(lo[l], hi[l], ek > 0);
    let cmax1 = select(hi[l], lo[l], ek > 0);
    let dl = pb[l] - pa[l];
    let dk = pb[k] - pa[k];
    // a . (c - v) = (c_k - v_k) (pb_l - pa_l) - (c_l - v_l) (pb_k - pa_k); pa and pb project
    // alike, so the triangle's range along the axis is spanned by pa and pc.
    let min_a = (cmin0 - pa[k]) * dl - (cmin1 - pa[l]) * dk;
    let min_c = (cmin0 - pc[k]) * dl - (cmin1 - pc[l]) * dk;
    if (min_a > 0.0 && min_c > 0.0) {
        return false;
    }
    let max_a = (cmax0 - pa[k]) * dl - (cmax1 - pa[l]) * dk;
    let max_c = (cmax0 - pc[k]) * dl - (cmax1 - pc[l]) * dk;
    if (max_a < 0.0 && max_c < 0.0) {
        return false;
    }
    return true;
}

// Whether the closed triangle (p0, p1, p2) and the closed box [lo, hi] share a point.
fn tri_box_overlap(p0: vec3f, p1: vec3f, p2: vec3f, lo: vec3f, hi: vec3f) -> bool {
    return tri_box_overlap_real(tb_vec3(p0), tb_vec3(p1), tb_vec3(p2), tb_vec3(lo), tb_vec3(hi));
}

fn tri_box_overlap_real(p0: tb_vec3, p1: tb_vec3, p2: tb_vec3, lo: tb_vec3, hi: tb_vec3) -> bool {
    // Box normals: the bounding boxes must overlap.
    let mn = min(min(p0, p1), p2);
    let mx = max(max(p0, p1), p2);
    if (any(mn > hi) || any(mx < lo)) {
        return false;
    }
    // A vertex inside settles it.
    if (tri_box_inside(p0, lo, hi) || tri_box_inside(p1, lo, hi) || tri_box_inside(p2, lo, hi)) {
        return true;
    }
    // Triangle normal: the box must reach the plane.
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let n = tb_vec3(
        e1.y * e2.z - e1.z * e2.y,
        e1.z * e2.x - e1.x * e2.z,
        e1.x * e2.y - e1.y * e2.x,
    );
    if (length(n) > TRI_BOX_NORMAL_EPS * length(e1) * length(e2)) {
        let cmin = select(hi, lo, n > tb_vec3(0.0));
        let cmax = select(lo, hi, n > tb_vec3(0.0));
        if (dot(n, cmin - p0) > 0.0 || dot(n, cmax - p0) < 0.0) {
            return false;
        }
    }
    // Edge x box-axis tests.
    for (var j = 0u; j < 3u; j++) {
        if (!tri_box_edge_axis(p0, p1, p2, lo, hi, j)
            || !tri_box_edge_axis(p1, p2, p0, lo, hi, j)
            || !tri_box_edge_axis(p2, p0, p1, lo, hi, j)) {
            return false;
        }
    }
    return true;
}
