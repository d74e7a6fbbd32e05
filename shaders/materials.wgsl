// The BSDFs the scenes need: two-sided Lambertian and the smooth dielectric. Rust twin:
// `tracer::materials`.

#import constants

// Exact Fresnel reflectance of an unpolarised wave at a dielectric interface: `cos_i` is the
// cosine on the incident side, `eta` = n_incident / n_transmitted. Total internal reflection
// gives 1.
fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let sin2_t = eta * eta * max(0.0, 1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) {
        return 1.0;
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

struct DielectricSample {
    wo: vec3f,
    // Throughput factor: 1 for reflection, (eta_i / eta_t)^2 for refraction (radiance is
    // compressed into a smaller solid angle on the denser side).
    weight: f32,
    refracted: bool,
}

// `wi` points towards the surface, `n` is the unit normal on the incident side
// (dot(wi, n) < 0), `eta` = n_incident / n_transmitted. Chooses reflection with probability F
// and refraction otherwise, so the weight carries no Fresnel factor.
fn sample_dielectric(wi: vec3f, n: vec3f, eta: f32, u: f32) -> DielectricSample {
    let cos_i = min(1.0, -dot(wi, n));
    let f = fresnel_dielectric(cos_i, eta);
    if (u < f) {
        return DielectricSample(wi + 2.0 * cos_i * n, 1.0, false);
    }
    let sin2_t = eta * eta * max(0.0, 1.0 - cos_i * cos_i);
    let cos_t = sqrt(max(0.0, 1.0 - sin2_t));
    let wt = eta * wi + (eta * cos_i - cos_t) * n;
    return DielectricSample(normalize(wt), eta * eta, true);
}
