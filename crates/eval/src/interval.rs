//! 95 % confidence intervals over seeds of the ratios between two modes (a
//! [`crate::summary::Pair`], e.g. learn/unguided).
//!
//! The method, chosen to be honest with as few as 3 seeds:
//!
//! 1. One ratio per seed, pairing the two modes by seed (seed `s` of the numerator mode
//!    against seed `s` of the denominator; a seed run in only one of them is left out).
//! 2. With `n >= 2` such ratios `q_s`, all finite and positive: `y_s = ln q_s`, their mean `ȳ` and
//!    sample standard deviation `s_y` (n - 1), and the Student-t interval
//!    `exp(ȳ ± t(0.975, n - 1) · s_y / √n)`.
//!
//! Why the log: a ratio is positive and multiplicative (errors and times enter as products),
//! the log makes its sampling distribution closer to normal, the interval stays positive, and
//! the interval of `1 / q` is exactly `1 / interval` (the same whichever mode is on top). Why
//! Student's t: with 3 seeds `s_y` is itself very uncertain, and `t(0.975, 2) = 4.30` (not the
//! normal 1.96) accounts for that, so the interval is wide, as it should be. The interval is
//! centred (on the log scale) on the geometric mean of the per-seed ratios.
//!
//! It covers the seed-to-seed noise only: the reference is the same for every seed, so its own
//! noise is a common bias, which the floor-corrected ratios remove. With one seed, or a
//! non-finite or non-positive ratio, there is no interval (`None`), never NaN.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The confidence level of every interval here.
pub const CONFIDENCE: f64 = 0.95;

/// A confidence interval `[lo, hi]` of a ratio, from `n` paired seeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
    /// Seeds (per-seed ratios) it was computed from.
    pub n: usize,
}

impl Interval {
    /// Whether `v` lies in `[lo, hi]`.
    pub fn contains(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }
}

/// The two-sided [`CONFIDENCE`] quantile of Student's t with `dof` degrees of freedom.
pub fn t_quantile(dof: usize) -> f64 {
    let t = StudentsT::new(0.0, 1.0, dof as f64).expect("dof >= 1");
    t.inverse_cdf(0.5 + CONFIDENCE / 2.0)
}

/// The log-t interval of per-seed `ratios` (see the module documentation).
pub fn log_t_interval(ratios: &[f64]) -> Option<Interval> {
    let n = ratios.len();
    if n < 2 || ratios.iter().any(|q| !(q.is_finite() && *q > 0.0)) {
        return None;
    }
    let logs: Vec<f64> = ratios.iter().map(|q| q.ln()).collect();
    let mean = logs.iter().sum::<f64>() / n as f64;
    let var = logs.iter().map(|y| (y - mean) * (y - mean)).sum::<f64>() / (n - 1) as f64;
    let half = t_quantile(n - 1) * (var / n as f64).sqrt();
    let (lo, hi) = ((mean - half).exp(), (mean + half).exp());
    (lo.is_finite() && hi.is_finite()).then_some(Interval { lo, hi, n })
}

/// The geometric mean of positive finite `ratios` (the centre of [`log_t_interval`]); `None`
/// if empty or any is not.
pub fn geometric_mean(ratios: &[f64]) -> Option<f64> {
    if ratios.is_empty() || ratios.iter().any(|q| !(q.is_finite() && *q > 0.0)) {
        return None;
    }
    Some((ratios.iter().map(|q| q.ln()).sum::<f64>() / ratios.len() as f64).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        assert!((t_quantile(1) - 12.706_204_736).abs() < 1e-6);
        assert!((t_quantile(2) - 4.302_652_730).abs() < 1e-6);
        assert!((t_quantile(29) - 2.045_229_642).abs() < 1e-6);
    }

    #[test]
    fn symmetric_under_inversion() {
        let q = [1.5, 2.5, 1.9];
        let a = log_t_interval(&q).unwrap();
        let inv: Vec<f64> = q.iter().map(|v| 1.0 / v).collect();
        let b = log_t_interval(&inv).unwrap();
        assert!((a.lo * b.hi - 1.0).abs() < 1e-12 && (a.hi * b.lo - 1.0).abs() < 1e-12);
    }

    #[test]
    fn none_without_a_spread_estimate_or_for_bad_ratios() {
        assert_eq!(log_t_interval(&[2.0]), None);
        assert_eq!(log_t_interval(&[]), None);
        assert_eq!(log_t_interval(&[2.0, f64::NAN]), None);
        assert_eq!(log_t_interval(&[2.0, -1.0]), None);
        assert_eq!(log_t_interval(&[2.0, 0.0]), None);
        assert_eq!(geometric_mean(&[]), None);
        let same = log_t_interval(&[2.0, 2.0, 2.0]).unwrap();
        assert!((same.lo - 2.0).abs() < 1e-12 && (same.hi - 2.0).abs() < 1e-12);
    }
}
