//! Measures the quantisation curves: the variance factor of guided sampling
//! for synthetic radiance fields (see `record::quantize`'s docs for the
//! numbers that chose the default). `log k=2`, `log k=3` are what-ifs with
//! 2 and 3 levels per octave, computed here only.
//!
//! `cargo run --release -p record --example curves [points]`

use record::measure::{SphereQuadrature, mean_variance_factor, measurement_normals, synthetic_fields};
use record::quantize::{Curve, max_radiance, quantize_bins, weights};

/// Log curve with `k` levels per octave (level 15 = max, clamped to 1).
fn log_k_weights(means: &[f32; 128], k: f64) -> [f32; 128] {
    let max = max_radiance(means) as f64;
    std::array::from_fn(|b| {
        let x = means[b] as f64;
        if x.is_nan() || max.is_nan() || x <= 0.0 || max <= 0.0 {
            return 0.0;
        }
        let level = (15.0 + (k * (x / max).log2() + 0.5).floor()).clamp(1.0, 15.0);
        ((level - 15.0) / k).exp2() as f32
    })
}

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1 << 20);
    let q = SphereQuadrature::fibonacci(n);
    let normals = measurement_normals();
    let fields = synthetic_fields();
    let columns = ["f32 bins", "linear", "lin-floor", "log k=1", "log k=2", "log k=3", "cosine"];
    for alpha in [1.0f32, 0.5] {
        println!(
            "\nalpha = {alpha}: variance factor (int f^2/p)/(int f)^2, f = L cos+, mean over {} normals, {n} points",
            normals.len()
        );
        print!("{:22}", "field");
        for c in columns {
            print!("{c:>10}");
        }
        println!();
        for (name, field) in &fields {
            let values = q.eval(field);
            let means = q.bin_means(&values);
            let guides: Vec<Option<[f32; 128]>> = vec![
                Some(means),
                Some(weights(&quantize_bins(&means, Curve::Linear), Curve::Linear)),
                Some(weights(&quantize_bins(&means, Curve::LinearFloor), Curve::LinearFloor)),
                Some(weights(&quantize_bins(&means, Curve::Log), Curve::Log)),
                Some(log_k_weights(&means, 2.0)),
                Some(log_k_weights(&means, 3.0)),
                None,
            ];
            print!("{name:22}");
            for g in &guides {
                let v = mean_variance_factor(&q, &values, g.as_ref(), &normals, alpha);
                print!("{v:>10.3}");
            }
            println!();
        }
    }
}
