//! Rust twins of `shaders/materials.wgsl`: the exact dielectric Fresnel term and the
//! reflect-or-refract sampler.

use glam::Vec3;

/// Unpolarised Fresnel reflectance; `eta` = n_incident / n_transmitted; 1 under total internal
/// reflection.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (rs * rs + rp * rp)
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricSample {
    pub wo: Vec3,
    pub weight: f32,
    pub refracted: bool,
}

/// `wi` towards the surface, `n` unit on the incident side, `u` uniform in [0, 1).
pub fn sample_dielectric(wi: Vec3, n: Vec3, eta: f32, u: f32) -> DielectricSample {
    let cos_i = (-wi.dot(n)).min(1.0);
    let f = fresnel_dielectric(cos_i, eta);
    if u < f {
        return DielectricSample { wo: wi + 2.0 * cos_i * n, weight: 1.0, refracted: false };
    }
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let wt = eta * wi + (eta * cos_i - cos_t) * n;
    DielectricSample { wo: wt.normalize(), weight: eta * eta, refracted: true }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_known_values() {
        // Normal incidence: ((n1 - n2) / (n1 + n2))^2 = 0.04 for glass.
        assert!((fresnel_dielectric(1.0, 1.0 / 1.5) - 0.04).abs() < 1e-6);
        // Symmetric from inside at normal incidence.
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        // Beyond the critical angle (41.8 deg for 1.5): total internal reflection.
        assert_eq!(fresnel_dielectric(43f32.to_radians().cos(), 1.5), 1.0);
        // Just below the critical angle it is not total yet.
        assert!(fresnel_dielectric(40f32.to_radians().cos(), 1.5) < 0.5);
        // Grazing from outside reflects everything.
        assert!(fresnel_dielectric(0.0, 1.0 / 1.5) > 0.999);
        // Brewster's angle: rp = 0, so F = rs^2 / 2.
        let tb = 1.5f32.atan();
        let f = fresnel_dielectric(tb.cos(), 1.0 / 1.5);
        let ct = (1.0 - (tb.sin() / 1.5).powi(2)).sqrt();
        let rs = (tb.cos() / 1.5 - ct) / (tb.cos() / 1.5 + ct);
        assert!((f - 0.5 * rs * rs).abs() < 1e-6);
    }

    #[test]
    fn snell_law_holds() {
        let n = Vec3::Z;
        for k in 1..20 {
            let th = k as f32 * 0.075;
            let wi = Vec3::new(th.sin(), 0.0, -th.cos());
            let s = sample_dielectric(wi, n, 1.0 / 1.33, 0.999);
            assert!(s.refracted);
            let sin_t = s.wo.x;
            assert!((th.sin() / 1.33 - sin_t).abs() < 1e-5, "{th}");
            assert!(s.wo.z < 0.0 && (s.wo.length() - 1.0).abs() < 1e-5);
        }
    }
}
