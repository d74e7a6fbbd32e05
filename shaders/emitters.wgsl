// Next-event estimation's emitter sampling: a power-proportional alias table over emissive
// triangles, then a uniform point on the triangle. Rust twin: `tracer::emitters`.

#import scene
#import sampling

struct LightSample {
    p: vec3f,
    // Unit normal of the emitter at p (front face side).
    n: vec3f,
    // Area density of having sampled p (pmf / area).
    pdf_area: f32,
    tri: u32,
}

// Picks an emitter with probability `pmf`: u.x chooses the column, u.y the coin.
fn pick_emitter(u: vec2f, count: u32) -> u32 {
    let i = min(u32(u.x * f32(count)), count - 1u);
    let e = emitters[i];
    return select(e.alias_to, i, u.y < e.prob);
}

fn sample_emitter(u_pick: vec2f, u_point: vec2f, count: u32) -> LightSample {
    let e = emitters[pick_emitter(u_pick, count)];
    let tri = bvh_tris[e.tri];
    let b = sample_triangle(u_point);
    let p = b.x * tri.v0 + b.y * tri.v1 + b.z * tri.v2;
    let n = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
    return LightSample(p, n, bitcast<f32>(tri.light_pdf), e.tri);
}
