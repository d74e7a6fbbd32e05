//! Statistics for testing samplers: Pearson's chi-square test with pooling of
//! low-expectation cells, the Šidák correction for a family of tests, and
//! equal-probability binnings of the project's sampling domains (cosine
//! hemisphere, triangle). Used by the GPU tests of this crate and of `tracer`.

/// Result of [`chi_square`].
#[derive(Debug, Clone, Copy)]
pub struct ChiSquare {
    pub statistic: f64,
    pub dof: usize,
    pub p_value: f64,
    /// Cells after pooling.
    pub cells: usize,
}

/// Pearson's chi-square test of `observed` counts against `expected` counts
/// (same length, same total). Cells are pooled in order of increasing
/// expectation until every pooled cell expects at least 5; cells expecting 0
/// must observe 0 (else p = 0). p-value from the regularised upper incomplete
/// gamma function: P(chi2_dof >= statistic) = Q(dof / 2, statistic / 2).
pub fn chi_square(observed: &[u64], expected: &[f64]) -> ChiSquare {
    assert_eq!(observed.len(), expected.len());
    let mut cells: Vec<(f64, f64)> = Vec::new();
    let mut zero_expected_hits = 0u64;
    for (&o, &e) in observed.iter().zip(expected) {
        if e <= 0.0 {
            zero_expected_hits += o;
        } else {
            cells.push((e, o as f64));
        }
    }
    if zero_expected_hits > 0 {
        return ChiSquare {
            statistic: f64::INFINITY,
            dof: cells.len().saturating_sub(1),
            p_value: 0.0,
            cells: cells.len(),
        };
    }
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut pooled: Vec<(f64, f64)> = Vec::new();
    let mut acc = (0.0, 0.0);
    for (e, o) in cells {
        acc.0 += e;
        acc.1 += o;
        if acc.0 >= 5.0 {
            pooled.push(acc);
            acc = (0.0, 0.0);
        }
    }
    if acc.0 > 0.0 {
        match pooled.last_mut() {
            Some(last) => {
                last.0 += acc.0;
                last.1 += acc.1;
            }
            None => pooled.push(acc),
        }
    }
    let statistic: f64 = pooled.iter().map(|&(e, o)| (o - e) * (o - e) / e).sum();
    let dof = pooled.len().saturating_sub(1);
    let p_value = chi_square_sf(dof, statistic);
    ChiSquare { statistic, dof, p_value, cells: pooled.len() }
}

/// Upper tail `P(X >= statistic)` of the chi-square distribution with `dof`
/// degrees of freedom: `Q(dof / 2, statistic / 2)`, the regularised upper
/// incomplete gamma function (1 for `statistic <= 0`, where statrs would
/// reject `x = 0`).
pub fn chi_square_sf(dof: usize, statistic: f64) -> f64 {
    if dof == 0 || statistic <= 0.0 {
        return 1.0;
    }
    if !statistic.is_finite() {
        return 0.0;
    }
    statrs::function::gamma::gamma_ur(dof as f64 / 2.0, statistic / 2.0)
}

/// Šidák-corrected per-test significance for a family of `tests` tests at
/// overall level `alpha`.
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests as f64)
}

/// Cells of equal probability under pdf cos(theta)/pi on the z-up
/// hemisphere: `n_theta` bins uniform in cos^2(theta) times `n_phi` bins
/// uniform in phi. Returns counts; directions below the horizon go to
/// `None` (counted separately by the caller).
pub fn bin_cosine(dirs: impl Iterator<Item = [f32; 3]>, n_theta: usize, n_phi: usize) -> (Vec<u64>, u64) {
    let mut counts = vec![0u64; n_theta * n_phi];
    let mut outside = 0;
    for [x, y, z] in dirs {
        if z.is_nan() || z < 0.0 {
            outside += 1;
            continue;
        }
        let c2 = (z as f64 * z as f64).min(1.0);
        let i = ((c2 * n_theta as f64) as usize).min(n_theta - 1);
        let phi = (y as f64).atan2(x as f64) + std::f64::consts::PI;
        let j = ((phi / std::f64::consts::TAU * n_phi as f64) as usize).min(n_phi - 1);
        counts[i * n_phi + j] += 1;
    }
    (counts, outside)
}

/// Cells of equal area on a triangle: the `n * n` sub-triangles of its
/// regular subdivision (n(n+1)/2 upright, n(n-1)/2 inverted), located from
/// barycentrics (b1, b2). Points on or beyond the far edge (rounding) are
/// returned as `outside`.
pub fn bin_triangle(barys: impl Iterator<Item = [f32; 3]>, n: usize) -> (Vec<u64>, u64) {
    let mut up = vec![0u64; n * n];
    let mut down = vec![0u64; n * n];
    let mut outside = 0;
    for [_, b1, b2] in barys {
        let (x, y) = (b1 as f64 * n as f64, b2 as f64 * n as f64);
        if x.is_nan() || y.is_nan() || x < 0.0 || y < 0.0 {
            outside += 1;
            continue;
        }
        let (i, j) = (x.floor() as usize, y.floor() as usize);
        let (fi, fj) = (x - i as f64, y - j as f64);
        if fi + fj < 1.0 {
            if i + j < n {
                up[i * n + j] += 1;
            } else {
                outside += 1;
            }
        } else if i + j + 1 < n {
            down[i * n + j] += 1;
        } else {
            outside += 1;
        }
    }
    let mut counts = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            if i + j < n {
                counts.push(up[i * n + j]);
            }
            if i + j + 1 < n {
                counts.push(down[i * n + j]);
            }
        }
    }
    assert_eq!(counts.len(), n * n);
    (counts, outside)
}
