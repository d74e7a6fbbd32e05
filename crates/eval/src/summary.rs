//! `summary.json`: per scene and mode, the mean and spread over seeds of frame rate, final
//! error, guide-build time and efficiency, plus, for each [`Pair`] of modes that both ran
//! (learn/unguided, learn/vct, vct/unguided), their efficiency ratio. It is computed from
//! [`FrameRow`]s only, so the report's numbers are exactly those of the CSVs.
//!
//! Every ratio has a 95 % confidence interval over seeds beside it (the `*_ci` fields,
//! [`crate::interval`] gives the method), and [`Comparison::by_metric`] gives the ratios under
//! each of the four error metrics, because the headline depends on the metric. Fields added
//! after the first runs are `#[serde(default)]` (and the two-mode `guided` is read as `vct`),
//! so an older `summary.json` (whose run metadata `xtask report` reuses) still reads.
//!
//! JSON has no NaN: a non-finite number is written as `null` and read back as NaN.

use crate::csv::{FrameRow, Mode};
use crate::image::{ImageError, write_atomically};
use crate::interval::{Interval, log_t_interval};
use crate::metrics::{ErrorMetric, efficiency_ratio};
use crate::reference::NoiseFloor;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Serde for f64 that may be NaN/Inf: written as `null`, read back as NaN.
pub mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() { s.serialize_f64(*v) } else { s.serialize_none() }
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Mean and spread of one quantity over seeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    #[serde(with = "nan_as_null")]
    pub mean: f64,
    /// Sample standard deviation (n - 1 in the denominator); 0 for a single value.
    #[serde(with = "nan_as_null")]
    pub std: f64,
    #[serde(with = "nan_as_null")]
    pub min: f64,
    #[serde(with = "nan_as_null")]
    pub max: f64,
    pub n: usize,
}

impl Stat {
    /// `None` for no values. A NaN among them makes mean and std NaN (it is not dropped).
    pub fn of(values: &[f64]) -> Option<Stat> {
        if values.is_empty() {
            return None;
        }
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let nan = values.iter().any(|v| v.is_nan());
        let min = if nan { f64::NAN } else { values.iter().copied().fold(f64::INFINITY, f64::min) };
        let max = if nan { f64::NAN } else { values.iter().copied().fold(f64::NEG_INFINITY, f64::max) };
        Some(Stat { mean, std, min, max, n })
    }
}

/// What the rows do not say: where and how the run was made.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunMeta {
    /// Adapter name and backend as wgpu reports them, e.g. "NVIDIA H100 (Vulkan)".
    pub adapter: String,
    /// UTC date of the run, `YYYY-MM-DD` (see [`utc_date`]).
    pub date: String,
    /// `git describe`/commit of the renderer that made the rows.
    pub revision: String,
    pub frames: u32,
    pub width: u32,
    pub height: u32,
    pub seeds: Vec<u64>,
    pub spp_per_frame: u32,
    /// Anything else worth keeping (reference spp, grid sizes, command line).
    #[serde(default)]
    pub extra: BTreeMap<String, String>,
    /// Per scene, what the reference's own noise adds to each error metric (from the
    /// reference's metadata); the floor-corrected figures subtract it.
    #[serde(default)]
    pub reference_floor: BTreeMap<String, crate::reference::NoiseFloor>,
}

/// One scene in one mode, over seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModeSummary {
    pub mode: Mode,
    pub seeds: Vec<u64>,
    /// The last frame every seed reached; "final" values are at this frame.
    pub frames: u32,
    /// Frames per second from GPU time: `frames / cum_gpu_s`, per seed.
    pub fps_gpu: Stat,
    /// Frames per second from wall time: `frames / cum_wall_s`, per seed.
    pub fps_wall: Stat,
    pub total_gpu_ms: Stat,
    pub total_wall_ms: Stat,
    pub final_mse: Stat,
    pub final_relmse: Stat,
    pub final_mse_srgb: Stat,
    /// FLIP per seed at its last frame up to `frames` that has one (the final frame when the
    /// run followed [`crate::metrics::flip_frame`]); `None` if no row has FLIP (older CSVs).
    #[serde(default)]
    pub final_flip: Option<Stat>,
    /// Mean guide GPU time (build or update, [`FrameRow::guide_ms`]) per frame (0 when
    /// unguided).
    pub guide_ms_per_frame: Stat,
    /// Guide GPU time summed over the frames.
    pub guide_ms_total: Stat,
    /// `1 / (final_mse * cum_gpu_s)` per seed.
    pub efficiency_gpu: Stat,
    /// Non-finite pixels of the running mean at the final frame, summed over seeds.
    pub nonfinite_final: u64,
    /// The most non-finite pixels in any one row.
    pub nonfinite_max: u64,
}

/// Two modes compared: `num` against `den` ("numerator over denominator"). Every ratio of a
/// [`Comparison`] is oriented so that above 1 means `num` is the more efficient, or (error
/// ratios) below 1 that `num` has the lower error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Pair {
    pub num: Mode,
    pub den: Mode,
}

impl Pair {
    pub const LEARN_UNGUIDED: Pair = Pair { num: Mode::Learn, den: Mode::Unguided };
    pub const LEARN_VCT: Pair = Pair { num: Mode::Learn, den: Mode::Vct };
    /// The poster's comparison (its "guided" is our vct).
    pub const VCT_UNGUIDED: Pair = Pair { num: Mode::Vct, den: Mode::Unguided };
    /// The pairs a summary compares, where both modes ran, in this order.
    pub const ALL: [Pair; 3] = [Pair::LEARN_UNGUIDED, Pair::LEARN_VCT, Pair::VCT_UNGUIDED];

    /// `"learn/unguided"`.
    pub fn label(self) -> String {
        self.to_string()
    }
}

impl std::fmt::Display for Pair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.num, self.den)
    }
}

/// One scene: every mode that ran and the comparison of every pair of them in [`Pair::ALL`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSummary {
    pub scene: String,
    pub unguided: Option<ModeSummary>,
    /// `guided` in summaries written before the learning guide existed.
    #[serde(alias = "guided")]
    pub vct: Option<ModeSummary>,
    /// Absent in summaries written before the learning guide.
    #[serde(default)]
    pub learn: Option<ModeSummary>,
    /// The reference's noise floor (`RunMeta::reference_floor`), if known.
    #[serde(default)]
    pub reference_floor: Option<crate::reference::NoiseFloor>,
    /// One per pair of [`Pair::ALL`] whose two modes both ran, in that order. (Summaries
    /// written before it had the vct/unguided comparison in fields of the scene itself; they
    /// read with this empty, which is all `xtask report` needs of them: the run metadata.)
    #[serde(default)]
    pub comparisons: Vec<Comparison>,
}

/// One pair's comparison in one scene, by linear MSE (the headline) and under every metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub pair: Pair,
    /// `(mse_den * t_den) / (mse_num * t_num)` from the means over seeds, GPU time: the
    /// efficiency of `num` over that of `den`. The headline figure.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu: Option<f64>,
    /// The same with wall time.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_wall: Option<f64>,
    /// The GPU-time ratio per seed (seeds present in both modes), for its spread.
    pub efficiency_ratio_gpu_per_seed: Option<Stat>,
    /// `mse_num / mse_den` at the final frame (means over seeds): below 1 means `num` helps.
    #[serde(with = "opt_nan_as_null", default)]
    pub mse_ratio: Option<f64>,
    /// [`Self::efficiency_ratio_gpu`] and [`Self::mse_ratio`] with the floor's linear MSE
    /// subtracted from both modes' MSE: unbiased however noisy the reference, and what the
    /// ratios would read against a converged one.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu_corrected: Option<f64>,
    #[serde(with = "opt_nan_as_null", default)]
    pub mse_ratio_corrected: Option<f64>,
    /// 95 % intervals over seeds of the ratios above ([`crate::interval`]), from the per-seed
    /// ratios of [`Self::by_metric`]'s linear-MSE entry; `None` with fewer than 2 paired seeds.
    pub efficiency_ratio_gpu_ci: Option<Interval>,
    pub efficiency_ratio_wall_ci: Option<Interval>,
    pub mse_ratio_ci: Option<Interval>,
    pub efficiency_ratio_gpu_corrected_ci: Option<Interval>,
    pub mse_ratio_corrected_ci: Option<Interval>,
    /// The comparison under each error metric ([`ErrorMetric::ALL`] order; FLIP only where
    /// the rows have it).
    pub by_metric: Vec<MetricComparison>,
}

/// `num` against `den` under one error metric, over the seeds run in both modes (paired by
/// seed), each at the last frame up to the common final frame where both modes have the
/// metric. Point estimates use the means over those seeds, like the headline; the intervals
/// use the per-seed ratios.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricComparison {
    pub metric: ErrorMetric,
    /// Final error per seed of the pair's `num` and `den` modes.
    pub final_num: Stat,
    pub final_den: Stat,
    /// `(err_den * t_den) / (err_num * t_num)` with GPU time, from the means over seeds.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu: Option<f64>,
    pub efficiency_ratio_gpu_ci: Option<Interval>,
    /// `err_num / err_den`: below 1 means `num` has the lower error.
    #[serde(with = "opt_nan_as_null", default)]
    pub error_ratio: Option<f64>,
    pub error_ratio_ci: Option<Interval>,
    /// The same with the reference's noise floor of this metric subtracted from both modes'
    /// error; `None` for FLIP (no additive floor), without a floor, or where the floor is not
    /// below the errors.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu_corrected: Option<f64>,
    pub efficiency_ratio_gpu_corrected_ci: Option<Interval>,
    #[serde(with = "opt_nan_as_null", default)]
    pub error_ratio_corrected: Option<f64>,
    pub error_ratio_corrected_ci: Option<Interval>,
    /// The per-seed values the intervals come from.
    pub per_seed: Vec<SeedRatio>,
}

/// One seed's ratios under one metric.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRatio {
    pub seed: u64,
    /// The frame compared.
    pub frame: u32,
    #[serde(with = "nan_as_null")]
    pub efficiency_ratio_gpu: f64,
    #[serde(with = "nan_as_null")]
    pub efficiency_ratio_wall: f64,
    #[serde(with = "nan_as_null")]
    pub error_ratio: f64,
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu_corrected: Option<f64>,
    #[serde(with = "opt_nan_as_null", default)]
    pub error_ratio_corrected: Option<f64>,
}

impl SceneSummary {
    pub fn mode(&self, mode: Mode) -> Option<&ModeSummary> {
        match mode {
            Mode::Unguided => self.unguided.as_ref(),
            Mode::Vct => self.vct.as_ref(),
            Mode::Learn => self.learn.as_ref(),
        }
    }

    /// The summaries of the modes that ran, in [`Mode::ALL`] order.
    pub fn modes(&self) -> impl Iterator<Item = &ModeSummary> {
        Mode::ALL.into_iter().filter_map(|m| self.mode(m))
    }

    /// The comparison of `pair`, if both its modes ran.
    pub fn comparison(&self, pair: Pair) -> Option<&Comparison> {
        self.comparisons.iter().find(|c| c.pair == pair)
    }

    /// The comparison of `pair` under `metric`, if the rows allowed one.
    pub fn metric(&self, pair: Pair, metric: ErrorMetric) -> Option<&MetricComparison> {
        self.comparison(pair)?.metric(metric)
    }
}

impl Comparison {
    /// The comparison under `metric`, if the rows allowed one.
    pub fn metric(&self, metric: ErrorMetric) -> Option<&MetricComparison> {
        self.by_metric.iter().find(|m| m.metric == metric)
    }
}

mod opt_nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) if x.is_finite() => s.serialize_some(x),
            _ => s.serialize_none(),
        }
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<f64>::deserialize(d)
    }
}

/// The whole `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub meta: RunMeta,
    /// In the order the scenes first appear in the rows.
    pub scenes: Vec<SceneSummary>,
}

#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    #[error("no frame rows")]
    NoRows,
    #[error("{}: {source}", path.display())]
    Json { path: PathBuf, source: serde_json::Error },
    #[error(transparent)]
    Io(#[from] ImageError),
}

/// Rows of one (scene, mode), grouped by seed and sorted by frame.
fn by_seed<'a>(rows: &'a [FrameRow], scene: &str, mode: Mode) -> BTreeMap<u64, Vec<&'a FrameRow>> {
    let mut m: BTreeMap<u64, Vec<&FrameRow>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.scene == scene && r.mode == mode) {
        m.entry(r.seed).or_default().push(r);
    }
    for v in m.values_mut() {
        v.sort_by_key(|r| r.frame);
    }
    m
}

/// Scene names in order of first appearance.
pub fn scenes_of(rows: &[FrameRow]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.scene) {
            out.push(r.scene.clone());
        }
    }
    out
}

/// Per frame (sorted), the spread over seeds of `value` for one scene and mode. Frames that
/// only some seeds reached are included with the seeds that have them (`Stat::n` says how many).
pub fn per_frame(
    rows: &[FrameRow],
    scene: &str,
    mode: Mode,
    value: impl Fn(&FrameRow) -> f64,
) -> Vec<(u32, Stat)> {
    let mut m: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.scene == scene && r.mode == mode) {
        m.entry(r.frame).or_default().push(value(r));
    }
    m.into_iter().filter_map(|(f, v)| Stat::of(&v).map(|s| (f, s))).collect()
}

fn mode_summary(rows: &[FrameRow], scene: &str, mode: Mode) -> Option<ModeSummary> {
    let seeds = by_seed(rows, scene, mode);
    let frames = seeds.values().map(|v| v.last().map_or(0, |r| r.frame)).min()?;
    // Per seed, the rows up to the common last frame.
    let runs: Vec<Vec<&FrameRow>> =
        seeds.values().map(|v| v.iter().copied().filter(|r| r.frame <= frames).collect()).collect();
    let last = |f: &dyn Fn(&FrameRow) -> f64| -> Stat {
        let v: Vec<f64> = runs.iter().map(|run| run.last().map_or(f64::NAN, |r| f(r))).collect();
        Stat::of(&v).expect("at least one seed")
    };
    let per_run = |f: &dyn Fn(&[&FrameRow]) -> f64| -> Stat {
        let v: Vec<f64> = runs.iter().map(|run| f(run)).collect();
        Stat::of(&v).expect("at least one seed")
    };
    let fps = |ms: f64, n: usize| n as f64 / (ms / 1000.0);
    Some(ModeSummary {
        mode,
        seeds: seeds.keys().copied().collect(),
        frames,
        fps_gpu: per_run(&|run| fps(run.last().map_or(f64::NAN, |r| r.cum_gpu_ms), run.len())),
        fps_wall: per_run(&|run| fps(run.last().map_or(f64::NAN, |r| r.cum_wall_ms), run.len())),
        total_gpu_ms: last(&|r| r.cum_gpu_ms),
        total_wall_ms: last(&|r| r.cum_wall_ms),
        final_mse: last(&|r| r.mse),
        final_relmse: last(&|r| r.relmse),
        final_mse_srgb: last(&|r| r.mse_srgb),
        final_flip: Stat::of(
            &runs.iter().filter_map(|run| run.iter().rev().find_map(|r| r.flip)).collect::<Vec<_>>(),
        ),
        guide_ms_per_frame: per_run(&|run| run.iter().map(|r| r.guide_ms).sum::<f64>() / run.len() as f64),
        guide_ms_total: per_run(&|run| run.iter().map(|r| r.guide_ms).sum::<f64>()),
        efficiency_gpu: last(&|r| crate::metrics::efficiency(r.mse, r.cum_gpu_ms / 1000.0)),
        nonfinite_final: runs.iter().filter_map(|run| run.last()).map(|r| r.nonfinite).sum(),
        nonfinite_max: runs.iter().flatten().map(|r| r.nonfinite).max().unwrap_or(0),
    })
}

/// One seed's errors and times in a pair's two modes at the same frame.
#[derive(Clone, Copy, Debug)]
struct SeedPair {
    seed: u64,
    frame: u32,
    /// (error, cumulative GPU ms, cumulative wall ms) of the numerator and the denominator.
    num: (f64, f64, f64),
    den: (f64, f64, f64),
}

/// Per seed run in both modes of `pair`, the last frame up to `frames` where both have
/// `metric`.
fn seed_pairs(rows: &[FrameRow], scene: &str, pair: Pair, metric: ErrorMetric, frames: u32) -> Vec<SeedPair> {
    let (nums, dens) = (by_seed(rows, scene, pair.num), by_seed(rows, scene, pair.den));
    let at = |run: &[&FrameRow], f: u32| {
        let r = run.iter().find(|r| r.frame == f)?;
        r.error(metric).map(|e| (e, r.cum_gpu_ms, r.cum_wall_ms))
    };
    dens.iter()
        .filter_map(|(&seed, d)| {
            let n = nums.get(&seed)?;
            d.iter().rev().filter(|r| r.frame <= frames).find_map(|r| {
                Some(SeedPair { seed, frame: r.frame, num: at(n, r.frame)?, den: at(d, r.frame)? })
            })
        })
        .collect()
}

/// `(efficiency ratio, error ratio)` of `num` over `den`, errors `en`, `ed` at times `tn`,
/// `td`, less `floor`; `None` unless both corrected errors are positive (else the correction
/// is noise).
fn corrected(en: f64, tn: f64, ed: f64, td: f64, floor: Option<f64>) -> Option<(f64, f64)> {
    let f = floor?;
    let (cn, cd) = (en - f, ed - f);
    (cn > 0.0 && cd > 0.0).then(|| (efficiency_ratio(cd, td, cn, tn), cn / cd))
}

fn seed_ratio(p: &SeedPair, floor: Option<f64>) -> SeedRatio {
    let (n, d) = (p.num, p.den);
    let c = corrected(n.0, n.1, d.0, d.1, floor);
    SeedRatio {
        seed: p.seed,
        frame: p.frame,
        efficiency_ratio_gpu: efficiency_ratio(d.0, d.1, n.0, n.1),
        efficiency_ratio_wall: efficiency_ratio(d.0, d.2, n.0, n.2),
        error_ratio: n.0 / d.0,
        efficiency_ratio_gpu_corrected: c.map(|c| c.0),
        error_ratio_corrected: c.map(|c| c.1),
    }
}

/// The interval of one per-seed value; `None` if any seed lacks it.
fn ci_of(per_seed: &[SeedRatio], f: impl Fn(&SeedRatio) -> Option<f64>) -> Option<Interval> {
    log_t_interval(&per_seed.iter().map(f).collect::<Option<Vec<f64>>>()?)
}

fn metric_comparison(
    rows: &[FrameRow],
    scene: &str,
    pair: Pair,
    metric: ErrorMetric,
    frames: u32,
    floor: Option<&NoiseFloor>,
) -> Option<MetricComparison> {
    let p = seed_pairs(rows, scene, pair, metric, frames);
    let stat = |f: &dyn Fn(&SeedPair) -> f64| Stat::of(&p.iter().map(f).collect::<Vec<_>>());
    let (en, ed) = (stat(&|p| p.num.0)?, stat(&|p| p.den.0)?);
    let (tn, td) = (stat(&|p| p.num.1)?.mean, stat(&|p| p.den.1)?.mean);
    let floor = floor.and_then(|f| metric.floor(f));
    let per_seed: Vec<SeedRatio> = p.iter().map(|p| seed_ratio(p, floor)).collect();
    let c = corrected(en.mean, tn, ed.mean, td, floor);
    Some(MetricComparison {
        metric,
        efficiency_ratio_gpu: Some(efficiency_ratio(ed.mean, td, en.mean, tn)),
        efficiency_ratio_gpu_ci: ci_of(&per_seed, |s| Some(s.efficiency_ratio_gpu)),
        error_ratio: Some(en.mean / ed.mean),
        error_ratio_ci: ci_of(&per_seed, |s| Some(s.error_ratio)),
        efficiency_ratio_gpu_corrected: c.map(|c| c.0),
        efficiency_ratio_gpu_corrected_ci: ci_of(&per_seed, |s| s.efficiency_ratio_gpu_corrected),
        error_ratio_corrected: c.map(|c| c.1),
        error_ratio_corrected_ci: ci_of(&per_seed, |s| s.error_ratio_corrected),
        final_num: en,
        final_den: ed,
        per_seed,
    })
}

/// `pair`'s comparison from its two modes' summaries `n`, `d` (the headline point estimates:
/// ratios of the means at each mode's final frame) and the rows (per metric, per seed).
fn comparison(
    rows: &[FrameRow],
    scene: &str,
    pair: Pair,
    (n, d): (&ModeSummary, &ModeSummary),
    floor: Option<&NoiseFloor>,
) -> Comparison {
    let frames = n.frames.min(d.frames);
    let by_metric: Vec<MetricComparison> = ErrorMetric::ALL
        .iter()
        .filter_map(|&m| metric_comparison(rows, scene, pair, m, frames, floor))
        .collect();
    let (en, ed) = (n.final_mse.mean, d.final_mse.mean);
    let (tn, td) = (n.total_gpu_ms.mean, d.total_gpu_ms.mean);
    // None where the floor is not below both MSEs (the correction would be noise).
    let corrected = corrected(en, tn, ed, td, floor.map(|f| f.mse));
    let mse = by_metric.iter().find(|m| m.metric == ErrorMetric::Mse);
    let seeds: &[SeedRatio] = mse.map_or(&[], |m| &m.per_seed);
    let per_seed: Vec<f64> = seeds.iter().map(|s| s.efficiency_ratio_gpu).collect();
    Comparison {
        pair,
        efficiency_ratio_gpu: Some(efficiency_ratio(ed, td, en, tn)),
        efficiency_ratio_wall: Some(efficiency_ratio(ed, d.total_wall_ms.mean, en, n.total_wall_ms.mean)),
        efficiency_ratio_gpu_per_seed: Stat::of(&per_seed),
        mse_ratio: Some(en / ed),
        efficiency_ratio_gpu_corrected: corrected.map(|c| c.0),
        mse_ratio_corrected: corrected.map(|c| c.1),
        efficiency_ratio_gpu_ci: mse.and_then(|m| m.efficiency_ratio_gpu_ci),
        efficiency_ratio_wall_ci: ci_of(seeds, |s| Some(s.efficiency_ratio_wall)),
        mse_ratio_ci: mse.and_then(|m| m.error_ratio_ci),
        efficiency_ratio_gpu_corrected_ci: mse.and_then(|m| m.efficiency_ratio_gpu_corrected_ci),
        mse_ratio_corrected_ci: mse.and_then(|m| m.error_ratio_corrected_ci),
        by_metric,
    }
}

fn scene_summary(rows: &[FrameRow], scene: &str, floor: Option<NoiseFloor>) -> SceneSummary {
    let mut s = SceneSummary {
        scene: scene.to_string(),
        unguided: mode_summary(rows, scene, Mode::Unguided),
        vct: mode_summary(rows, scene, Mode::Vct),
        learn: mode_summary(rows, scene, Mode::Learn),
        reference_floor: floor,
        comparisons: Vec::new(),
    };
    s.comparisons = Pair::ALL
        .into_iter()
        .filter_map(|pair| {
            let modes = s.mode(pair.num).zip(s.mode(pair.den))?;
            Some(comparison(rows, scene, pair, modes, floor.as_ref()))
        })
        .collect();
    s
}

impl Summary {
    /// Summarises `rows` (any order, any number of scenes, modes and seeds).
    pub fn from_rows(meta: RunMeta, rows: &[FrameRow]) -> Result<Summary, SummaryError> {
        if rows.is_empty() {
            return Err(SummaryError::NoRows);
        }
        let scenes = scenes_of(rows)
            .iter()
            .map(|s| scene_summary(rows, s, meta.reference_floor.get(s).copied()))
            .collect();
        Ok(Summary { meta, scenes })
    }

    pub fn scene(&self, name: &str) -> Option<&SceneSummary> {
        self.scenes.iter().find(|s| s.scene == name)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("summary serialises")
    }

    /// Writes pretty JSON atomically.
    pub fn write_json(&self, path: &Path) -> Result<(), SummaryError> {
        let text = self.to_json();
        write_atomically(path, |tmp| {
            std::fs::write(tmp, text.as_bytes()).map_err(|e| ImageError::Io { path: tmp.into(), source: e })
        })?;
        Ok(())
    }

    pub fn read_json(path: &Path) -> Result<Summary, SummaryError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ImageError::Io { path: path.into(), source: e })?;
        serde_json::from_str(&text).map_err(|source| SummaryError::Json { path: path.into(), source })
    }
}

/// `YYYY-MM-DD` (UTC) of a time, without a date-time crate.
pub fn utc_date(t: std::time::SystemTime) -> String {
    let secs = t.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    // Howard Hinnant's days-to-civil.
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}
