// Sampling primitives shared by the path tracer and the guide.
// Rust twin: `gpu::sampling` (same operations in the same order).

#import constants

// Shirley & Chiu's concentric square-to-disk map (in the form of PBRT v3,
// 13.6.2): area-preserving, low distortion, no rejection.
fn sample_disk_concentric(u: vec2f) -> vec2f {
    let o = 2.0 * u - vec2f(1.0);
    if (o.x == 0.0 && o.y == 0.0) {
        return vec2f(0.0);
    }
    var r: f32;
    var theta: f32;
    if (abs(o.x) > abs(o.y)) {
        r = o.x;
        theta = PI_OVER_4 * (o.y / o.x);
    } else {
        r = o.y;
        theta = PI_OVER_2 - PI_OVER_4 * (o.x / o.y);
    }
    return r * vec2f(cos(theta), sin(theta));
}

// Cosine-weighted direction on the z-up hemisphere (Malley's method: the
// concentric disk sample lifted onto the hemisphere). `z` is computed from the
// disk radius, not from the trig results, so it is exact up to one sqrt and
// never falls below zero. pdf (solid angle) = cos(theta) / pi.
fn cosine_hemisphere(u: vec2f) -> vec3f {
    let o = 2.0 * u - vec2f(1.0);
    let r = max(abs(o.x), abs(o.y));
    let d = sample_disk_concentric(u);
    let z = sqrt(max(0.0, (1.0 - r) * (1.0 + r)));
    return vec3f(d.x, d.y, z);
}

fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    return max(cos_theta, 0.0) * INV_PI;
}

// Orthonormal basis around a unit normal `n`, Duff et al. 2017, "Building an
// Orthonormal Basis, Revisited" (JCGT 6(1)), listing 3. Columns are
// (tangent, bitangent, n), so `onb(n) * v` takes a z-up local vector `v` to
// world space and `transpose(onb(n)) * w` takes it back. The sign uses
// `n.z >= 0.0`, so n.z = -0.0 counts as positive (the Rust twin does the same).
fn onb(n: vec3f) -> mat3x3f {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3f(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3f(b, s + n.y * n.y * a, -n.y);
    return mat3x3f(t, bt, n);
}

// Uniform point on a triangle as barycentrics (b0, b1, b2), square-root
// parametrisation (Osada et al. 2002; PBRT v3, 13.6.5):
// p = b0 * p0 + b1 * p1 + b2 * p2, pdf = 1 / area.
fn sample_triangle(u: vec2f) -> vec3f {
    let su0 = sqrt(u.x);
    let b0 = 1.0 - su0;
    let b1 = u.y * su0;
    return vec3f(b0, b1, 1.0 - b0 - b1);
}
