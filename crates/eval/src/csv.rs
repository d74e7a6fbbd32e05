//! Per-frame measurements as CSV: one [`FrameRow`] per (scene, mode, seed, frame). These files
//! are the raw data of a run; the summary, the plots and the report are computed from them, so
//! every number in the report can be traced back to a row.
//!
//! (This module is `eval::csv`; the `csv` crate is reached as `::csv`.)

use crate::image::{ImageError, write_atomically};
use crate::metrics::ErrorMetric;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The estimators a run compares.
///
/// `Vct` was called "guided" before the learning guide existed: files written then (CSV
/// rows, `summary.json`, reference metadata) say `guided`, which still reads as `Vct` (serde
/// alias, [`std::str::FromStr`]), so committed results stay readable. New files say `vct`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Path directions from the BSDF only: the baseline.
    Unguided,
    /// The poster's guide: irradiance records built once per run by voxel cone tracing (the
    /// poster's "guided").
    #[serde(alias = "guided")]
    Vct,
    /// A guide that learns from the path tracer's own samples as the frames go on.
    Learn,
}

impl Mode {
    /// Every mode, in the order tables, plots and files list them.
    pub const ALL: [Mode; 3] = [Mode::Unguided, Mode::Vct, Mode::Learn];

    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Unguided => "unguided",
            Mode::Vct => "vct",
            Mode::Learn => "learn",
        }
    }

    /// The label older files use for this mode, if any: `guided` for `Vct`, from before the
    /// learning guide.
    pub fn legacy_label(self) -> Option<&'static str> {
        match self {
            Mode::Vct => Some("guided"),
            Mode::Unguided | Mode::Learn => None,
        }
    }

    /// Whether the mode samples from a guide (and so may spend time building or updating it).
    pub fn is_guided(self) -> bool {
        self != Mode::Unguided
    }

    /// The names a scene folder's CSV of this mode may have, preferred first: `{label}.csv`,
    /// then the legacy `guided.csv` for `Vct` (runs from before the rename).
    pub fn csv_names(self) -> Vec<String> {
        std::iter::once(self.as_str()).chain(self.legacy_label()).map(|l| format!("{l}.csv")).collect()
    }

    /// The CSV of this mode in `dir` ([`Mode::csv_names`], first that exists); `None` if the
    /// run had no such mode.
    pub fn find_csv(self, dir: &Path) -> Option<PathBuf> {
        self.csv_names().into_iter().map(|n| dir.join(n)).find(|p| p.is_file())
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    /// A mode's label, or a legacy one (`guided` is `Vct`).
    fn from_str(s: &str) -> Result<Mode, String> {
        Mode::ALL.into_iter().find(|m| m.as_str() == s || m.legacy_label() == Some(s)).ok_or_else(|| {
            let labels: Vec<&str> = Mode::ALL.iter().map(|m| m.as_str()).collect();
            format!("unknown mode {s:?} (expected one of {}; guided means vct)", labels.join(", "))
        })
    }
}

/// One frame of one run. Times are milliseconds; the error columns are those of the running
/// mean after this frame against the reference (see [`crate::metrics`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRow {
    pub scene: String,
    pub mode: Mode,
    pub seed: u64,
    /// 1-based frame number.
    pub frame: u32,
    /// Samples per pixel accumulated so far (after this frame).
    pub spp: u32,
    /// GPU time of this frame from timestamp queries, guide build included.
    pub gpu_ms: f64,
    /// Wall-clock time of this frame (submit to readback).
    pub wall_ms: f64,
    /// Sum of `gpu_ms` over frames 1..=frame.
    pub cum_gpu_ms: f64,
    /// Sum of `wall_ms` over frames 1..=frame.
    pub cum_wall_ms: f64,
    pub mse: f64,
    pub relmse: f64,
    pub mse_srgb: f64,
    /// GPU time of this frame's guide work (vct: the whole build, on frame 1; learn: its
    /// update), part of `gpu_ms`; 0 when unguided.
    pub guide_ms: f64,
    /// Pixels of the running mean with a NaN/Inf channel, left out of the error columns.
    pub nonfinite: u64,
    /// Mean FLIP of the tone-mapped running mean ([`crate::metrics::flip`]); empty (`None`)
    /// on frames where it was not computed ([`crate::metrics::flip_frame`]) and in CSVs written
    /// before the column existed.
    #[serde(default)]
    pub flip: Option<f64>,
}

impl FrameRow {
    /// The value of one error metric; `None` for FLIP where it was not computed.
    pub fn error(&self, metric: ErrorMetric) -> Option<f64> {
        match metric {
            ErrorMetric::Mse => Some(self.mse),
            ErrorMetric::RelMse => Some(self.relmse),
            ErrorMetric::MseSrgb => Some(self.mse_srgb),
            ErrorMetric::Flip => self.flip,
        }
    }
}

/// The header line, in column order.
pub const FRAME_COLUMNS: [&str; 15] = [
    "scene",
    "mode",
    "seed",
    "frame",
    "spp",
    "gpu_ms",
    "wall_ms",
    "cum_gpu_ms",
    "cum_wall_ms",
    "mse",
    "relmse",
    "mse_srgb",
    "guide_ms",
    "nonfinite",
    "flip",
];

/// The header of CSVs written before the `flip` column (still read, FLIP then `None`).
pub const FRAME_COLUMNS_BEFORE_FLIP: &[&str] = FRAME_COLUMNS.split_last().unwrap().1;

#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    #[error("{}: {source}", path.display())]
    Csv { path: PathBuf, source: ::csv::Error },
    #[error("{}: header is {found:?}, expected {expected:?}", path.display())]
    Header { path: PathBuf, found: Vec<String>, expected: Vec<String> },
    #[error(transparent)]
    Io(#[from] ImageError),
}

/// Writes `rows` (with a header) to any writer.
pub fn write_rows_to<W: std::io::Write>(w: W, rows: &[FrameRow]) -> Result<(), ::csv::Error> {
    let mut wr = ::csv::Writer::from_writer(w);
    if rows.is_empty() {
        wr.write_record(FRAME_COLUMNS)?;
    }
    for r in rows {
        wr.serialize(r)?;
    }
    wr.flush()?;
    Ok(())
}

/// Writes `rows` to `path` atomically (temporary file + rename).
pub fn write_rows(path: &Path, rows: &[FrameRow]) -> Result<(), CsvError> {
    write_atomically(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(|e| ImageError::Io { path: tmp.into(), source: e })?;
        write_rows_to(std::io::BufWriter::new(file), rows)
            .map_err(|e| ImageError::Format { path: tmp.into(), message: e.to_string() })
    })?;
    Ok(())
}

/// Reads rows written by [`write_rows`]; the header must be exactly [`FRAME_COLUMNS`] or, for
/// an older run, [`FRAME_COLUMNS_BEFORE_FLIP`].
pub fn read_rows(path: &Path) -> Result<Vec<FrameRow>, CsvError> {
    let csv_err = |source| CsvError::Csv { path: path.into(), source };
    let mut rd = ::csv::Reader::from_path(path).map_err(csv_err)?;
    let header: Vec<String> = rd.headers().map_err(csv_err)?.iter().map(str::to_string).collect();
    if header != FRAME_COLUMNS && header != FRAME_COLUMNS_BEFORE_FLIP {
        return Err(CsvError::Header {
            path: path.into(),
            found: header,
            expected: FRAME_COLUMNS.iter().map(|s| s.to_string()).collect(),
        });
    }
    rd.deserialize().collect::<Result<Vec<FrameRow>, _>>().map_err(csv_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_parse_back_and_guided_is_vct() {
        for m in Mode::ALL {
            assert_eq!(m.as_str().parse::<Mode>(), Ok(m));
            assert_eq!(m.to_string(), m.as_str());
        }
        assert_eq!(Mode::ALL.map(Mode::as_str), ["unguided", "vct", "learn"]);
        assert_eq!("guided".parse::<Mode>(), Ok(Mode::Vct));
        let e = "Guided".parse::<Mode>().unwrap_err();
        assert!(e.contains("unguided, vct, learn"), "{e}");
        assert!(!Mode::Unguided.is_guided() && Mode::Vct.is_guided() && Mode::Learn.is_guided());
    }

    #[test]
    fn serde_writes_the_new_label_and_reads_the_old() {
        assert_eq!(serde_json::to_string(&Mode::Vct).unwrap(), "\"vct\"");
        assert_eq!(serde_json::from_str::<Mode>("\"guided\"").unwrap(), Mode::Vct);
        assert_eq!(serde_json::from_str::<Mode>("\"learn\"").unwrap(), Mode::Learn);
    }

    #[test]
    fn csv_names_prefer_the_label() {
        assert_eq!(Mode::Vct.csv_names(), ["vct.csv", "guided.csv"]);
        assert_eq!(Mode::Learn.csv_names(), ["learn.csv"]);
        assert_eq!(Mode::Unguided.csv_names(), ["unguided.csv"]);
    }
}
