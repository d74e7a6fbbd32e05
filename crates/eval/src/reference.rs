//! References: the high-spp render each scene's error is measured against, and the
//! checkpoints that let a long reference render stop and resume.
//!
//! A reference is `NAME.exr` plus `NAME.json` ([`ReferenceMeta`]) beside it. The metadata holds
//! the SHA-256 of the scene file's bytes and the size; [`check`] refuses a reference whose hash
//! or size does not match the scene being measured, and says which command rebuilds it,
//! because an error measured against the wrong picture is a wrong number, not a warning.
//!
//! A checkpoint holds the running sums (sum and sum of squares per pixel and channel, in f64 so
//! that 10^5 samples still add exactly enough) and the metadata, in one binary file that ends
//! in a SHA-256 of everything before it. It is written to a temporary file and renamed, so an
//! interrupted write leaves the previous checkpoint whole, and a damaged file is refused.

use crate::csv::Mode;
use crate::image::{ImageError, RgbImage, read_exr, write_atomically, write_exr};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a reference image is and how it was made; stored as JSON beside the EXR.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceMeta {
    /// The scene file as passed to the command (e.g. `scenes/cornell-wall.glb`).
    pub scene: String,
    /// Lower-case hex SHA-256 of the scene file's bytes ([`scene_hash`]).
    pub scene_hash: String,
    pub width: u32,
    pub height: u32,
    /// Samples per pixel accumulated so far.
    pub spp_done: u64,
    /// Samples per pixel the reference is meant to reach.
    pub spp_target: u64,
    pub seed: u64,
    /// Revision of the renderer that started it (see `revisions` for all that added to it).
    pub renderer_revision: String,
    /// Every renderer revision that added samples, in the order they first did: the image is
    /// the work of all of them. Empty in files written before the field existed, which say
    /// only `renderer_revision` ([`ReferenceMeta::contributing_revisions`]).
    #[serde(default)]
    pub revisions: Vec<String>,
    pub adapter: String,
    /// Which estimator rendered it (all converge to the same image; `guided` in older files
    /// reads as [`Mode::Vct`]).
    pub mode: Mode,
    /// Render time so far, seconds.
    pub seconds: f64,
    /// How the guided estimator was set up (`vct alpha=0.5 emitters=on`); absent when unguided.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guide: Option<String>,
    /// The part of each error metric that is the reference's own noise ([`NoiseFloor`]);
    /// written when the reference is finished.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_floor: Option<NoiseFloor>,
}

/// What a reference's own noise adds to each error metric measured against it.
///
/// A run's image `x` and the reference `r` are independent estimates of the same image, so
/// `E[(x - r)^2] = E[(x - mu)^2] + Var(r)`: the measured MSE is the true MSE plus the variance of
/// the reference's pixel means, which the reference estimates from its own sums of squares.
/// Subtracting the floor gives an unbiased MSE however few samples the reference has; the
/// relMSE and sRGB floors are first-order (the reference is also in relMSE's denominator, and
/// the sRGB curve is linearised at the reference's value).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseFloor {
    pub mse: f64,
    pub relmse: f64,
    pub mse_srgb: f64,
}

impl ReferenceMeta {
    pub fn is_complete(&self) -> bool {
        self.spp_done >= self.spp_target
    }

    /// The revisions whose samples it holds: `revisions`, or `renderer_revision` alone for files
    /// from before `revisions` existed.
    pub fn contributing_revisions(&self) -> Vec<String> {
        if self.revisions.is_empty() { vec![self.renderer_revision.clone()] } else { self.revisions.clone() }
    }

    /// Notes that `revision` added samples (once; the first contributor stays first).
    pub fn record_revision(&mut self, revision: &str) {
        let mut all = self.contributing_revisions();
        if !all.iter().any(|r| r == revision) {
            all.push(revision.to_string());
        }
        self.revisions = all;
    }

    /// The same fields as EXR string attributes (`voxguide.*`), so the EXR describes itself too.
    pub fn to_exr_metadata(&self) -> BTreeMap<String, String> {
        let v = serde_json::to_value(self).expect("metadata serialises");
        v.as_object()
            .expect("a struct is an object")
            .iter()
            .map(|(k, v)| (k.clone(), v.as_str().map_or_else(|| v.to_string(), str::to_string)))
            .collect()
    }

    /// The command that rebuilds this reference at `width`x`height`, with the same estimator.
    pub fn rebuild_command(&self, width: u32, height: u32) -> String {
        self.rebuild_command_for(&self.scene, width, height)
    }

    /// [`Self::rebuild_command`] naming the scene file as `scene`.
    fn rebuild_command_for(&self, scene: &str, width: u32, height: u32) -> String {
        let guided = if self.guide.is_some() { " --guide vct" } else { "" };
        format!("{}{guided}", rebuild_command(scene, width, height))
    }
}

/// `cargo xtask reference --scene FILE --size WxH`.
pub fn rebuild_command(scene: &str, width: u32, height: u32) -> String {
    format!("cargo xtask reference --scene {scene} --size {width}x{height}")
}

/// Lower-case hex SHA-256 of a scene file's bytes.
pub fn scene_hash(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// `dir/{scene stem}-{w}x{h}.exr`: where the reference of a scene at a size lives.
pub fn reference_path(dir: &Path, scene_file: &Path, width: u32, height: u32) -> PathBuf {
    let stem = scene_file.file_stem().map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
    dir.join(format!("{stem}-{width}x{height}.exr"))
}

/// The metadata file beside a reference EXR: `x.exr` -> `x.json`.
pub fn meta_path(exr: &Path) -> PathBuf {
    exr.with_extension("json")
}

/// The checkpoint file of a reference EXR: `x.exr` -> `x.ckpt`.
pub fn checkpoint_path(exr: &Path) -> PathBuf {
    exr.with_extension("ckpt")
}

/// A reference that does not belong to the scene or size being measured.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("stale reference for {scene}: {}; rebuild it with `{command}`", reasons.join("; "))]
pub struct StaleReference {
    pub scene: String,
    pub reasons: Vec<String>,
    /// The command that rebuilds it.
    pub command: String,
}

/// Refuses `meta` unless it was rendered from exactly these scene bytes at `width`x`height`.
pub fn check(
    meta: &ReferenceMeta,
    scene_bytes: &[u8],
    width: u32,
    height: u32,
) -> Result<(), StaleReference> {
    let mut reasons = Vec::new();
    let hash = scene_hash(scene_bytes);
    if meta.scene_hash != hash {
        reasons.push(format!(
            "scene hash {} does not match the scene file's {}",
            short(&meta.scene_hash),
            short(&hash)
        ));
    }
    if (meta.width, meta.height) != (width, height) {
        reasons.push(format!("it is {}x{}, the run is {width}x{height}", meta.width, meta.height));
    }
    if reasons.is_empty() {
        Ok(())
    } else {
        Err(StaleReference {
            scene: meta.scene.clone(),
            reasons,
            command: meta.rebuild_command(width, height),
        })
    }
}

fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error("no reference at {}; build it with `{command}`", path.display())]
    Missing { path: PathBuf, command: String },
    #[error(transparent)]
    Stale(#[from] StaleReference),
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
    /// A checkpoint made by another renderer revision: its samples and this build's may not
    /// be the same estimator, so mixing them needs the user's word for it.
    #[error(
        "{} was rendered by revision {checkpoint}, this is revision {current}; pass --force-resume to add this revision's samples to it, or delete it to start over",
        path.display()
    )]
    OtherRevision { path: PathBuf, checkpoint: String, current: String },
    #[error(transparent)]
    Image(#[from] ImageError),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> ImageError + '_ {
    move |e| ImageError::Io { path: path.into(), source: e }
}

/// Writes the reference EXR (with the metadata as attributes) and its JSON file.
pub fn write_reference(exr: &Path, img: &RgbImage, meta: &ReferenceMeta) -> Result<(), ReferenceError> {
    if (img.width, img.height) != (meta.width, meta.height) {
        return Err(ReferenceError::Invalid {
            path: exr.into(),
            message: format!(
                "image is {}x{} but metadata says {}x{}",
                img.width, img.height, meta.width, meta.height
            ),
        });
    }
    write_exr(exr, img, &meta.to_exr_metadata())?;
    let json = serde_json::to_string_pretty(meta).expect("metadata serialises");
    let mp = meta_path(exr);
    write_atomically(&mp, |tmp| std::fs::write(tmp, json.as_bytes()).map_err(io_err(tmp)))?;
    Ok(())
}

/// Reads `x.json` beside `exr`.
pub fn read_meta(exr: &Path) -> Result<ReferenceMeta, ReferenceError> {
    let mp = meta_path(exr);
    let text = std::fs::read_to_string(&mp).map_err(io_err(&mp))?;
    serde_json::from_str(&text).map_err(|e| ReferenceError::Invalid { path: mp, message: e.to_string() })
}

/// Loads the reference at `exr` for the scene file `scene_file` at `width`x`height`, refusing a
/// missing, stale or inconsistent one with the command that (re)builds it.
pub fn load_reference(
    exr: &Path,
    scene_file: &Path,
    width: u32,
    height: u32,
) -> Result<(RgbImage, ReferenceMeta), ReferenceError> {
    let command = rebuild_command(&scene_file.display().to_string(), width, height);
    if !exr.exists() || !meta_path(exr).exists() {
        return Err(ReferenceError::Missing { path: exr.into(), command });
    }
    let meta = read_meta(exr)?;
    let scene = std::fs::read(scene_file).map_err(io_err(scene_file))?;
    check(&meta, &scene, width, height).map_err(|mut s| {
        s.command = meta.rebuild_command_for(&scene_file.display().to_string(), width, height);
        s
    })?;
    let (img, _) = read_exr(exr)?;
    if (img.width, img.height) != (width, height) {
        return Err(StaleReference {
            scene: meta.scene.clone(),
            reasons: vec![format!(
                "the EXR is {}x{} although its metadata says {width}x{height}",
                img.width, img.height
            )],
            command,
        }
        .into());
    }
    Ok((img, meta))
}

/// Running per-pixel sums of a reference, in f64: its accumulation over many batches,
/// checkpointed to disk ([`write_checkpoint`]), with its noise floor. Each batch is one
/// `tracer::Accumulation` (a GPU readback's f32 sums), added with [`ReferenceSums::add_sums`].
/// The two stay two types on purpose: this crate is GPU-free and depends on no voxguide crate,
/// and one f64 type for both would change the bits of the tracer's f32 mean.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceSums {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel added so far.
    pub spp: u64,
    pub sum: Vec<[f64; 3]>,
    pub sum_sq: Vec<[f64; 3]>,
}

impl ReferenceSums {
    pub fn new(width: u32, height: u32) -> ReferenceSums {
        let n = width as usize * height as usize;
        ReferenceSums { width, height, spp: 0, sum: vec![[0.0; 3]; n], sum_sq: vec![[0.0; 3]; n] }
    }

    /// Adds one sample per pixel (a 1-spp frame).
    pub fn add_sample(&mut self, frame: &[[f32; 3]]) {
        assert_eq!(frame.len(), self.sum.len(), "frame size");
        for ((s, q), f) in self.sum.iter_mut().zip(&mut self.sum_sq).zip(frame) {
            for c in 0..3 {
                let v = f64::from(f[c]);
                s[c] += v;
                q[c] += v * v;
            }
        }
        self.spp += 1;
    }

    /// Adds a batch of `spp` samples per pixel already summed (e.g. on the GPU).
    pub fn add_sums(&mut self, sum: &[[f32; 3]], sum_sq: &[[f32; 3]], spp: u64) {
        assert!(sum.len() == self.sum.len() && sum_sq.len() == self.sum.len(), "batch size");
        for (i, (s, q)) in sum.iter().zip(sum_sq).enumerate() {
            for c in 0..3 {
                self.sum[i][c] += f64::from(s[c]);
                self.sum_sq[i][c] += f64::from(q[c]);
            }
        }
        self.spp += spp;
    }

    /// The mean image (black before the first sample).
    pub fn mean(&self) -> RgbImage {
        let k = if self.spp > 0 { 1.0 / self.spp as f64 } else { 0.0 };
        RgbImage::new(self.width, self.height, self.sum.iter().map(|s| s.map(|v| (v * k) as f32)).collect())
    }

    /// Mean over pixels and channels of the estimated variance of the per-pixel mean: the
    /// expected MSE of this reference against the converged image (its own noise floor).
    pub fn mean_variance_of_mean(&self) -> f64 {
        self.noise_floor().map_or(f64::NAN, |f| f.mse)
    }

    /// The noise floor of each metric against this accumulation's mean ([`NoiseFloor`]), from
    /// the per-pixel sample variance over `spp`: the variance of the mean for independent
    /// frames, which is why `xtask reference` renders with independent pixel positions (the
    /// stratified sampler's correlated frames would make it an overestimate); `None` below
    /// 2 spp.
    pub fn noise_floor(&self) -> Option<NoiseFloor> {
        if self.spp < 2 {
            return None;
        }
        let n = self.spp as f64;
        let (mut mse, mut rel, mut srgb) = (0.0, 0.0, 0.0);
        for (s, q) in self.sum.iter().zip(&self.sum_sq) {
            for c in 0..3 {
                let mean = s[c] / n;
                let v = ((q[c] - s[c] * mean) / (n - 1.0)).max(0.0) / n;
                mse += v;
                rel += v / (mean * mean + 0.01);
                let d = srgb_slope(mean);
                srgb += d * d * v;
            }
        }
        let k = 1.0 / (3 * self.sum.len()) as f64;
        Some(NoiseFloor { mse: mse * k, relmse: rel * k, mse_srgb: srgb * k })
    }
}

/// Slope of the clamped sRGB curve ([`crate::image::srgb_encode`]) at `x`: 0 where it clamps.
fn srgb_slope(x: f64) -> f64 {
    if !(0.0..1.0).contains(&x) {
        0.0
    } else if x <= 0.003_130_8 {
        12.92
    } else {
        1.055 / 2.4 * x.powf(1.0 / 2.4 - 1.0)
    }
}

const CHECKPOINT_MAGIC: &[u8; 8] = b"VXGACC01";

/// Hashes everything written through it.
struct HashingWriter<W: Write> {
    inner: W,
    hash: Sha256,
}

impl<W: Write> Write for HashingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `acc` and `meta` (whose `spp_done` and size must agree with it) atomically.
///
/// Layout (little-endian): magic `VXGACC01`, u32 JSON length, the [`ReferenceMeta`] JSON, u32
/// width, u32 height, u64 spp, `3 * w * h` f64 sums, `3 * w * h` f64 sums of squares, then the
/// 32-byte SHA-256 of all the bytes before it.
pub fn write_checkpoint(
    path: &Path,
    meta: &ReferenceMeta,
    acc: &ReferenceSums,
) -> Result<(), ReferenceError> {
    if (meta.width, meta.height, meta.spp_done) != (acc.width, acc.height, acc.spp) {
        return Err(ReferenceError::Invalid {
            path: path.into(),
            message: format!(
                "metadata ({}x{}, {} spp) does not describe the accumulation ({}x{}, {} spp)",
                meta.width, meta.height, meta.spp_done, acc.width, acc.height, acc.spp
            ),
        });
    }
    let json = serde_json::to_vec(meta).expect("metadata serialises");
    write_atomically(path, |tmp| {
        let file = std::fs::File::create(tmp).map_err(io_err(tmp))?;
        let mut w =
            HashingWriter { inner: std::io::BufWriter::with_capacity(1 << 20, file), hash: Sha256::new() };
        let body = |w: &mut HashingWriter<_>| -> std::io::Result<()> {
            w.write_all(CHECKPOINT_MAGIC)?;
            w.write_all(&(json.len() as u32).to_le_bytes())?;
            w.write_all(&json)?;
            w.write_all(&acc.width.to_le_bytes())?;
            w.write_all(&acc.height.to_le_bytes())?;
            w.write_all(&acc.spp.to_le_bytes())?;
            for px in acc.sum.iter().chain(&acc.sum_sq) {
                for v in px {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
            Ok(())
        };
        body(&mut w).map_err(io_err(tmp))?;
        let digest = w.hash.finalize();
        let mut inner = w.inner;
        inner.write_all(&digest).map_err(io_err(tmp))?;
        let file =
            inner.into_inner().map_err(|e| ImageError::Io { path: tmp.into(), source: e.into_error() })?;
        // On disk before the rename, so a crash cannot leave a renamed but empty file.
        file.sync_all().map_err(io_err(tmp))
    })?;
    Ok(())
}

/// Reads a checkpoint written by [`write_checkpoint`], refusing a truncated or damaged file.
pub fn read_checkpoint(path: &Path) -> Result<(ReferenceMeta, ReferenceSums), ReferenceError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    let bad = |message: String| ReferenceError::Invalid { path: path.into(), message };
    if bytes.len() < CHECKPOINT_MAGIC.len() + 4 + 16 + 32 || &bytes[..8] != CHECKPOINT_MAGIC {
        return Err(bad("not a voxguide checkpoint (bad magic or too short)".into()));
    }
    let (body, digest) = bytes.split_at(bytes.len() - 32);
    if Sha256::digest(body).as_slice() != digest {
        return Err(bad("checksum mismatch: the checkpoint is truncated or damaged".into()));
    }
    let mut at = 8usize;
    let mut take = |n: usize| -> Result<&[u8], ReferenceError> {
        let s = body.get(at..at + n).ok_or_else(|| bad("checkpoint ends early".into()))?;
        at += n;
        Ok(s)
    };
    let u32_at = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
    let json_len = u32_at(take(4)?) as usize;
    let meta: ReferenceMeta =
        serde_json::from_slice(take(json_len)?).map_err(|e| bad(format!("metadata: {e}")))?;
    let width = u32_at(take(4)?);
    let height = u32_at(take(4)?);
    let spp = u64::from_le_bytes(take(8)?.try_into().expect("8 bytes"));
    let n = width as usize * height as usize;
    let floats = take(n * 3 * 8 * 2)?;
    if at != body.len() {
        return Err(bad(format!("{} bytes after the data", body.len() - at)));
    }
    let mut it = floats.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
    let mut px = || [it.next().unwrap(), it.next().unwrap(), it.next().unwrap()];
    let sum: Vec<[f64; 3]> = (0..n).map(|_| px()).collect();
    let sum_sq: Vec<[f64; 3]> = (0..n).map(|_| px()).collect();
    if (meta.width, meta.height, meta.spp_done) != (width, height, spp) {
        return Err(bad("metadata does not describe the data".into()));
    }
    Ok((meta, ReferenceSums { width, height, spp, sum, sum_sq }))
}

/// The checkpoint at `path` to resume from, if there is one: `None` when there is no file,
/// [`StaleReference`] when it is of another scene (hash), size or seed, and
/// [`ReferenceError::OtherRevision`] when `revision` would be a new contributor, unless
/// `force_revision`.
///
/// A revision is the whole renderer's commit (with a fingerprint of uncommitted changes): no
/// narrower notion of "the estimator's code" can be checked, so any change counts.
pub fn resume(
    path: &Path,
    scene_bytes: &[u8],
    (width, height): (u32, u32),
    seed: u64,
    revision: &str,
    force_revision: bool,
) -> Result<Option<(ReferenceMeta, ReferenceSums)>, ReferenceError> {
    if !path.exists() {
        return Ok(None);
    }
    let (meta, acc) = read_checkpoint(path)?;
    check(&meta, scene_bytes, width, height)?;
    let made_by = meta.contributing_revisions();
    if !made_by.iter().any(|r| r == revision) && !force_revision {
        return Err(ReferenceError::OtherRevision {
            path: path.into(),
            checkpoint: made_by.join(", "),
            current: revision.into(),
        });
    }
    if meta.seed != seed {
        return Err(StaleReference {
            scene: meta.scene.clone(),
            reasons: vec![format!(
                "checkpoint seed {} is not the requested {seed} (delete {} to start over)",
                meta.seed,
                path.display()
            )],
            command: meta.rebuild_command(width, height),
        }
        .into());
    }
    Ok(Some((meta, acc)))
}
