//! The measurement that chose the default quantisation curve (see
//! record::quantize), at a lower quadrature resolution: the log curve stays
//! within 20% of unquantised bins on every synthetic field and beats the
//! linear curves on the high-dynamic-range one.

use record::measure::{SphereQuadrature, mean_variance_factor, measurement_normals, synthetic_fields};
use record::quantize::{Curve, quantize_bins, weights};

#[test]
fn log_curve_is_the_robust_default() {
    assert_eq!(Curve::DEFAULT, Curve::Log);
    let q = SphereQuadrature::fibonacci(1 << 17);
    let normals = measurement_normals();
    for (name, field) in synthetic_fields() {
        let values = q.eval(&field);
        let means = q.bin_means(&values);
        let v = |w: Option<&[f32; 128]>, alpha| mean_variance_factor(&q, &values, w, &normals, alpha);
        let w = |c: Curve| weights(&quantize_bins(&means, c), c);
        for alpha in [1.0f32, 0.5] {
            let best = v(Some(&means), alpha);
            let log = v(Some(&w(Curve::Log)), alpha);
            let cosine = v(None, alpha);
            eprintln!("{name:22} alpha {alpha}: f32 bins {best:.3}, log {log:.3}, cosine {cosine:.3}");
            assert!(log.is_finite() && log <= 1.2 * best, "{name} alpha {alpha}: log {log}, bins {best}");
            if name != "uniform" {
                // (Uniform light: cosine sampling is ideal and the guide, which
                // ignores the cosine, loses about 1.5x.)
                assert!(log < cosine, "{name}: guiding worse than the BSDF");
            }
        }
        if name.starts_with("hdr") {
            let log = v(Some(&w(Curve::Log)), 0.5);
            assert!(log < 0.8 * v(Some(&w(Curve::Linear)), 0.5));
            assert!(log < 0.5 * v(Some(&w(Curve::LinearFloor)), 0.5));
        }
        if name.starts_with("sun") {
            // Linear zeroes lit bins: pure guiding would be biased, hence inf.
            assert!(v(Some(&w(Curve::Linear)), 1.0).is_infinite());
        }
    }
}
