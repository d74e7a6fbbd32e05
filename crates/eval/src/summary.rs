//! `summary.json`: per scene and mode, the mean and spread over seeds of frame rate, final
//! error, guide-build time and efficiency, plus the guided/unguided efficiency ratio. It is
//! computed from [`FrameRow`]s only, so the report's numbers are exactly those of the CSVs.
//!
//! JSON has no NaN: a non-finite number is written as `null` and read back as NaN.

use crate::csv::{FrameRow, Mode};
use crate::image::{ImageError, write_atomically};
use crate::metrics::efficiency_ratio;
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
    /// Mean guide-build GPU time per frame (0 when unguided).
    pub guide_ms_per_frame: Stat,
    /// Guide-build GPU time summed over the frames.
    pub guide_ms_total: Stat,
    /// `1 / (final_mse * cum_gpu_s)` per seed.
    pub efficiency_gpu: Stat,
    /// Non-finite pixels of the running mean at the final frame, summed over seeds.
    pub nonfinite_final: u64,
    /// The most non-finite pixels in any one row.
    pub nonfinite_max: u64,
}

/// One scene: both modes and their comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneSummary {
    pub scene: String,
    pub unguided: Option<ModeSummary>,
    pub guided: Option<ModeSummary>,
    /// `(mse_u * t_u) / (mse_g * t_g)` from the means over seeds, GPU time. The headline figure.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu: Option<f64>,
    /// The same with wall time.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_wall: Option<f64>,
    /// The GPU-time ratio per seed (seeds present in both modes), for its spread.
    pub efficiency_ratio_gpu_per_seed: Option<Stat>,
    /// `mse_g / mse_u` at the final frame (means over seeds): below 1 means guiding helps.
    #[serde(with = "opt_nan_as_null", default)]
    pub mse_ratio: Option<f64>,
    /// The reference's noise floor (`RunMeta::reference_floor`), if known.
    #[serde(default)]
    pub reference_floor: Option<crate::reference::NoiseFloor>,
    /// [`Self::efficiency_ratio_gpu`] and [`Self::mse_ratio`] with the floor's linear MSE
    /// subtracted from both modes' MSE: unbiased however noisy the reference, and what the
    /// ratios would read against a converged one.
    #[serde(with = "opt_nan_as_null", default)]
    pub efficiency_ratio_gpu_corrected: Option<f64>,
    #[serde(with = "opt_nan_as_null", default)]
    pub mse_ratio_corrected: Option<f64>,
}

impl SceneSummary {
    pub fn mode(&self, mode: Mode) -> Option<&ModeSummary> {
        match mode {
            Mode::Unguided => self.unguided.as_ref(),
            Mode::Guided => self.guided.as_ref(),
        }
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
        guide_ms_per_frame: per_run(&|run| run.iter().map(|r| r.guide_ms).sum::<f64>() / run.len() as f64),
        guide_ms_total: per_run(&|run| run.iter().map(|r| r.guide_ms).sum::<f64>()),
        efficiency_gpu: last(&|r| crate::metrics::efficiency(r.mse, r.cum_gpu_ms / 1000.0)),
        nonfinite_final: runs.iter().filter_map(|run| run.last()).map(|r| r.nonfinite).sum(),
        nonfinite_max: runs.iter().flatten().map(|r| r.nonfinite).max().unwrap_or(0),
    })
}

fn scene_summary(
    rows: &[FrameRow],
    scene: &str,
    floor: Option<crate::reference::NoiseFloor>,
) -> SceneSummary {
    let unguided = mode_summary(rows, scene, Mode::Unguided);
    let guided = mode_summary(rows, scene, Mode::Guided);
    let (mut ratio_gpu, mut ratio_wall, mut per_seed, mut mse_ratio) = (None, None, None, None);
    if let (Some(u), Some(g)) = (&unguided, &guided) {
        ratio_gpu = Some(efficiency_ratio(
            u.final_mse.mean,
            u.total_gpu_ms.mean,
            g.final_mse.mean,
            g.total_gpu_ms.mean,
        ));
        ratio_wall = Some(efficiency_ratio(
            u.final_mse.mean,
            u.total_wall_ms.mean,
            g.final_mse.mean,
            g.total_wall_ms.mean,
        ));
        mse_ratio = Some(g.final_mse.mean / u.final_mse.mean);
        let frames = u.frames.min(g.frames);
        let at = |mode: Mode| -> BTreeMap<u64, (f64, f64)> {
            by_seed(rows, scene, mode)
                .into_iter()
                .filter_map(|(s, v)| {
                    v.into_iter().rfind(|r| r.frame <= frames).map(|r| (s, (r.mse, r.cum_gpu_ms)))
                })
                .collect()
        };
        let (us, gs) = (at(Mode::Unguided), at(Mode::Guided));
        let ratios: Vec<f64> = us
            .iter()
            .filter_map(|(s, &(mu, tu))| gs.get(s).map(|&(mg, tg)| efficiency_ratio(mu, tu, mg, tg)))
            .collect();
        per_seed = Stat::of(&ratios);
    }
    // None where the floor is not below both MSEs (the correction would be noise).
    let corrected = floor.zip(unguided.as_ref().zip(guided.as_ref())).and_then(|(f, (u, g))| {
        let (mu, mg) = (u.final_mse.mean - f.mse, g.final_mse.mean - f.mse);
        (mu > 0.0 && mg > 0.0)
            .then(|| (efficiency_ratio(mu, u.total_gpu_ms.mean, mg, g.total_gpu_ms.mean), mg / mu))
    });
    SceneSummary {
        scene: scene.to_string(),
        unguided,
        guided,
        efficiency_ratio_gpu: ratio_gpu,
        efficiency_ratio_wall: ratio_wall,
        efficiency_ratio_gpu_per_seed: per_seed,
        mse_ratio,
        reference_floor: floor,
        efficiency_ratio_gpu_corrected: corrected.map(|c| c.0),
        mse_ratio_corrected: corrected.map(|c| c.1),
    }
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
