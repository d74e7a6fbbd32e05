//! `results/report.md`: the poster's results table (FPS and MSE per scene and mode) beside the
//! poster's own numbers (the poster's "guided" is our vct), the efficiency comparison of every
//! pair of modes that ran (learn/unguided, learn/vct, vct/unguided; a two-mode run has only
//! vct/unguided), and the plots and images, linked
//! relatively so the folder can be moved or browsed as is. Everything in it comes from a
//! [`Summary`], which comes from the CSVs: the report adds no numbers of its own except the
//! poster's, which are quoted from its figure captions.

use crate::csv::Mode;
use crate::image::{ImageError, write_atomically};
use crate::interval::Interval;
use crate::metrics::ErrorMetric;
use crate::summary::{Comparison, MetricComparison, ModeSummary, Pair, RunMeta, SceneSummary, Stat, Summary};
use std::fmt::Write as _;
use std::path::{Component, Path};

/// One result the poster reports (Figures 3 and 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PosterResult {
    /// The poster's name for the scene.
    pub scene: &'static str,
    /// A scene whose name contains this (case-insensitive) is this poster scene.
    pub key: &'static str,
    pub mode: Mode,
    pub fps: f64,
    pub mse: f64,
}

/// The poster's numbers, from the captions of its Figures 3 and 4 (its guided estimator is
/// [`Mode::Vct`]; it has no learning guide).
pub const POSTER: [PosterResult; 4] = [
    PosterResult { scene: "Cornell box", key: "cornell", mode: Mode::Unguided, fps: 26.3, mse: 0.044 },
    PosterResult { scene: "Cornell box", key: "cornell", mode: Mode::Vct, fps: 25.8, mse: 0.039 },
    PosterResult { scene: "under water", key: "underwater", mode: Mode::Unguided, fps: 15.4, mse: 0.045 },
    PosterResult { scene: "under water", key: "underwater", mode: Mode::Vct, fps: 15.0, mse: 0.036 },
];

/// How the poster's numbers were made.
pub const POSTER_SETUP: &str =
    "NVIDIA GeForce GTX 1070 (notebook), 1024 x 1024, 30 frames, MSE against the converged image";

/// The poster's result for a scene (matched by name, ignoring case and `-`/`_`) and mode.
pub fn poster_result(scene: &str, mode: Mode) -> Option<&'static PosterResult> {
    let name: String = scene.to_lowercase().chars().filter(|c| !matches!(c, '-' | '_' | ' ')).collect();
    POSTER.iter().find(|p| p.mode == mode && name.contains(p.key))
}

/// A figure to embed: caption and path (relative to the report's folder, or made so).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Figure {
    pub caption: String,
    pub path: String,
}

impl Figure {
    /// A figure at `path`, linked relative to `report_dir`.
    pub fn new(caption: impl Into<String>, report_dir: &Path, path: &Path) -> Figure {
        Figure { caption: caption.into(), path: relative_link(report_dir, path) }
    }
}

/// Plots and images of one scene.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SceneFigures {
    pub scene: String,
    pub plots: Vec<Figure>,
    /// Renders, reference, error maps.
    pub images: Vec<Figure>,
}

/// Everything the report links to.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ReportLinks {
    pub scenes: Vec<SceneFigures>,
    /// Files worth pointing at (CSV, summary.json), as (label, path).
    pub data: Vec<Figure>,
}

/// `path` relative to `base` as a Markdown link with `/` separators (as given if unrelated).
pub fn relative_link(base: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(base).unwrap_or(path);
    rel.components()
        .filter_map(|c| match c {
            Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
            Component::ParentDir => Some("..".into()),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// A number to three significant figures, in exponent form when very small or large.
pub fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() { "n/a".into() } else { format!("{v}") };
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-4..5).contains(&e) { format!("{:.*}", (2 - e).max(0) as usize, v) } else { format!("{v:.2e}") }
}

/// `mean ± std` (std only with more than one seed, to two significant figures).
fn pm(s: &Stat, f: impl Fn(f64) -> String) -> String {
    if s.n > 1 { format!("{} ± {}", f(s.mean), sig2(s.std)) } else { f(s.mean) }
}

/// Two significant figures (a spread needs no more).
pub fn sig2(v: f64) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-4..5).contains(&e) { format!("{:.*}", (1 - e).max(0) as usize, v) } else { format!("{v:.1e}") }
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or_else(|| "–".into(), f)
}

fn ratio(v: f64) -> String {
    if v.is_finite() { format!("{v:.3}") } else { "n/a".into() }
}

/// A ratio and its 95 % interval, `1.234 [1.100, 1.385]`; `[–]` where there is none (one seed),
/// `–` without a ratio.
pub fn ratio_ci(v: Option<f64>, ci: Option<Interval>) -> String {
    if v.is_none() {
        return "–".into();
    }
    let ci = ci.map_or_else(|| "–".into(), |c| format!("{}, {}", ratio(c.lo), ratio(c.hi)));
    format!("{} [{ci}]", opt(v, ratio))
}

/// How the intervals are made, for the report's text (the method is [`crate::interval`]'s).
pub const INTERVAL_METHOD: &str = "Brackets are 95 % confidence intervals over seeds: one ratio per \
     seed (the two modes paired by seed), a Student-t interval on the log of the per-seed ratios \
     (n − 1 degrees of freedom; t = 4.30 for 3 seeds), exponentiated back. With one seed there is none \
     ([–]). They cover the seed-to-seed noise, not the reference's own noise, which is common to all \
     seeds (the floor-corrected figures remove its bias).";

/// What FLIP is here, for the report's text.
pub const FLIP_METHOD: &str = "*FLIP* is the mean LDR-FLIP error (NVIDIA's perceptual metric, crate \
     `nv-flip`, 67 pixels per degree) of the tone-mapped images: clamped to [0, 1], sRGB-encoded, 8-bit, \
     like the PNG images. It costs about 0.5 s of CPU per 1024 x 1024 image, so `reproduce` computes it \
     only at frames 1, 2, 4, 8, ... and the last (`eval::flip_frame`); its efficiency uses the GPU time \
     up to that frame.";

fn mode_row(out: &mut String, summary: &Summary, scene: &SceneSummary, m: &ModeSummary) {
    let poster = poster_result(&scene.scene, m.mode);
    let eff = match scene.comparison(Pair { num: m.mode, den: Mode::Unguided }) {
        Some(c) => ratio_ci(c.efficiency_ratio_gpu, c.efficiency_ratio_gpu_ci),
        None if m.mode == Mode::Unguided => "1 (baseline)".into(),
        None => "–".into(),
    };
    let guide =
        if m.mode.is_guided() { pm(&m.guide_ms_per_frame, |v| format!("{v:.2}")) } else { "–".into() };
    let meta = &summary.meta;
    let _ = writeln!(
        out,
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        scene.scene,
        m.mode,
        pm(&m.fps_gpu, sig3),
        pm(&m.fps_wall, sig3),
        poster.map_or("–".into(), |p| format!("{:.1}", p.fps)),
        pm(&m.final_mse_srgb, sig3),
        poster.map_or("–".into(), |p| format!("{:.3}", p.mse)),
        pm(&m.final_mse, sig3),
        pm(&m.final_relmse, sig3),
        m.final_flip.as_ref().map_or("–".into(), |f| pm(f, sig3)),
        eff,
        guide,
        meta.adapter,
        meta.date,
        meta.revision,
    );
}

/// Which clock measured the frames and each guide pass, and in what order the modes ran, as the
/// run recorded it (runs from before it did say so).
fn clocks(meta: &RunMeta) -> String {
    let schedule = meta.extra.get("schedule").map_or(
        "schedule not recorded: runs before it did ran all unguided seeds, then all guided (vct) ones",
        String::as_str,
    );
    format!("{schedule}; {}", pass_clocks(meta))
}

fn pass_clocks(meta: &RunMeta) -> String {
    let frames = meta.extra.get("clock.frames").map_or("clock not recorded", String::as_str);
    match meta.extra.get("clock.guide").filter(|g| !g.is_empty()) {
        Some(guide) => format!("frames: {frames}; guide passes: {guide}"),
        None => format!("frames: {frames}"),
    }
}

/// The report's Markdown.
pub fn render_report(summary: &Summary, links: &ReportLinks) -> String {
    let mut out = String::new();
    run_header(&mut out, summary);
    modes(&mut out, summary);
    headline(&mut out, summary);
    frame_table(&mut out, summary);
    pair_table(&mut out, summary);
    by_metric(&mut out, summary);
    warnings(&mut out, summary);
    figures(&mut out, links);
    out
}

/// Title, the run (adapter, date, revision, size, seeds), the poster's set-up, the references
/// and the quick-run banner.
fn run_header(out: &mut String, summary: &Summary) {
    let meta = &summary.meta;
    let _ = writeln!(
        out,
        "# voxguide: reproduction of \"An Unbiased Hybrid Rendering Approach to Path Guiding\"\n"
    );
    let seeds: Vec<String> = meta.seeds.iter().map(u64::to_string).collect();
    let _ = writeln!(
        out,
        "Run on **{}**, {} (revision `{}`): {} x {}, {} frames at {} spp per frame, seeds {}.\n",
        meta.adapter,
        meta.date,
        meta.revision,
        meta.width,
        meta.height,
        meta.frames,
        meta.spp_per_frame,
        if seeds.is_empty() { "–".into() } else { seeds.join(", ") },
    );
    let _ = writeln!(out, "Poster: {POSTER_SETUP}.\n");
    let refs: Vec<String> = summary
        .scenes
        .iter()
        .filter_map(|s| {
            let spp = meta.extra.get(&format!("reference_spp.{}", s.scene))?;
            let mode =
                meta.extra.get(&format!("reference_mode.{}", s.scene)).map_or("unguided", String::as_str);
            Some(format!("{} {spp} spp ({mode})", s.scene))
        })
        .collect();
    if !refs.is_empty() {
        let _ = writeln!(out, "References: {}.\n", refs.join("; "));
    }
    let blocks: Vec<String> = summary
        .scenes
        .iter()
        .filter_map(|s| {
            let per_mode: Vec<String> = Mode::ALL
                .into_iter()
                .filter_map(|m| {
                    let spread = meta.extra.get(&format!("blocks.{}.{m}", s.scene))?;
                    Some(match meta.extra.get(&format!("faces.{}.{m}", s.scene)) {
                        Some(faces) => format!("{m} {spread} (faces {faces})"),
                        None => format!("{m} {spread}"),
                    })
                })
                .collect();
            (!per_mode.is_empty()).then(|| format!("{} {}", s.scene, per_mode.join(", ")))
        })
        .collect();
    if !blocks.is_empty() {
        let _ = writeln!(
            out,
            "Voxel blocks (seed 0, last frame; `xtask/src/blocks.rs`): the spread of the error map's voxel means \
             in the guide's grid over that in a grid shifted by half a voxel, and in brackets the face contrast, \
             the mean squared jump of the error across the guide's voxel faces over that across the shifted \
             grid's; both near 1 without blocks, and the unguided image's (no blocks) is each scene's baseline: {}.\n",
            blocks.join("; ")
        );
    }
    let guided: Vec<String> = summary
        .scenes
        .iter()
        .filter_map(|s| {
            Some(format!("{} {}", s.scene, meta.extra.get(&format!("guided_frames.{}.learn", s.scene))?))
        })
        .collect();
    if !guided.is_empty() {
        let _ = writeln!(
            out,
            "Frames in which learn sampled its guide in every tile (the others ran the unguided kernel in a \
             few probe tiles or in all, or the guide in a few probe tiles, chosen per frame by measured variance x \
             time; ARCHITECTURE.md § 3.11), and the guided kernel's work in whole frames: {}.\n",
            guided.join("; ")
        );
    }
    if meta.extra.get("preset").is_some_and(|p| p == "quick") {
        let _ = writeln!(
            out,
            "> **Quick run** (`cargo xtask reproduce --quick`): a first look at small size, few frames and \
             one seed against low-spp references made on the fly; no interval over seeds. The experiment \
             is `cargo xtask reproduce`.\n"
        );
    }
}

/// What a mode is, for the report's text.
fn mode_description(mode: Mode) -> &'static str {
    match mode {
        Mode::Unguided => "*unguided* draws path directions from the BSDF only (the baseline)",
        Mode::Vct => {
            "*vct* is the poster's guide (the poster's \"guided\"): irradiance records built once per \
             run by voxel cone tracing"
        }
        Mode::Learn => {
            "*learn* is a guide that learns from the path tracer's own samples as the frames go on"
        }
    }
}

/// The modes of the run, and how a pair's ratios read.
fn modes(out: &mut String, summary: &Summary) {
    let present: Vec<&str> = Mode::ALL
        .into_iter()
        .filter(|&m| summary.scenes.iter().any(|s| s.mode(m).is_some()))
        .map(mode_description)
        .collect();
    let _ = writeln!(
        out,
        "Modes: {}. A pair *a/b* compares mode *a* against mode *b*: an efficiency ratio above 1 means *a* \
         reaches *b*'s error in less GPU time.\n",
        present.join("; ")
    );
}

/// Per scene and mode: frame rate, every error and the efficiency ratio against unguided.
fn frame_table(out: &mut String, summary: &Summary) {
    let meta = &summary.meta;
    let _ = writeln!(out, "## Frame rate and error after the last frame\n");
    let clocks = clocks(meta);
    let _ = writeln!(
        out,
        "Mean ± standard deviation over seeds. *MSE (sRGB)* is the MSE of the clamped sRGB image in [0, 1], \
         the scale the poster's MSE is compared on; *MSE (linear)* and *relMSE* are of linear RGB. \
         {FLIP_METHOD} FPS (GPU) is frames / total GPU time, guide build and record totals included \
         ({clocks}); FPS (wall) uses wall-clock time. Efficiency ratio of a mode m against unguided = \
         (MSE_u x t_u) / (MSE_m x t_m) with linear MSE and GPU time: above 1, its guide pays for its cost; \
         the other pairs are in *Comparisons*, the other metrics' ratios in *Efficiency by error metric*. \
         {INTERVAL_METHOD}\n"
    );
    let _ = writeln!(
        out,
        "| Scene | Mode | FPS (GPU) | FPS (wall) | Poster FPS | MSE (sRGB) | Poster MSE | MSE (linear) | relMSE | FLIP | Efficiency ratio vs unguided (linear MSE, GPU time) [95 % CI] | Guide build [ms/frame] | Adapter | Date | Revision |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(15));
    for scene in &summary.scenes {
        for m in scene.modes() {
            mode_row(out, summary, scene, m);
        }
    }
    out.push('\n');
}

/// Every pair of modes by linear MSE, with the poster's ratios (vct/unguided) and the
/// floor-corrected ones.
fn pair_table(out: &mut String, summary: &Summary) {
    let _ = writeln!(out, "## Comparisons\n");
    let _ = writeln!(
        out,
        "Each row compares the pair's first mode (*num*) against its second (*den*). The reference is itself a \
         Monte Carlo estimate: its noise adds its pixel-mean variance (the *floor*) to every measured MSE and pulls \
         both ratios towards 1. The *floor-corrected* columns subtract it from both modes' linear MSE, which makes \
         them unbiased (see `eval::reference::NoiseFloor`); the floor is given as a share of the final MSE of *den*. \
         The poster's ratios exist for vct/unguided only.\n"
    );
    let _ = writeln!(
        out,
        "All ratios here are of linear MSE (the other metrics follow below), with 95 % intervals over \
         seeds in brackets.\n"
    );
    let _ = writeln!(
        out,
        "| Scene | Pair num/den | Efficiency ratio (linear MSE, GPU time) [95 % CI] | per-seed ratio (mean ± std, min..max) | Efficiency ratio (linear MSE, wall time) [95 % CI] | MSE ratio num/den (linear, ours) [95 % CI] | MSE ratio (poster) | FPS ratio num/den (ours) | FPS ratio (poster) | Guide build total of num [ms] | Reference floor / den MSE | Efficiency ratio (linear MSE), floor-corrected [95 % CI] | MSE ratio num/den (linear), floor-corrected [95 % CI] |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(13));
    for s in &summary.scenes {
        for c in &s.comparisons {
            pair_row(out, s, c);
        }
    }
    out.push('\n');
}

/// One pair's row of [`pair_table`].
fn pair_row(out: &mut String, s: &SceneSummary, c: &Comparison) {
    let (num, den) = (s.mode(c.pair.num), s.mode(c.pair.den));
    let poster = poster_result(&s.scene, c.pair.num).zip(poster_result(&s.scene, c.pair.den));
    let poster_mse = poster.map(|(n, d)| n.mse / d.mse);
    let poster_fps = poster.map(|(n, d)| n.fps / d.fps);
    let fps = num.zip(den).map(|(n, d)| n.fps_gpu.mean / d.fps_gpu.mean);
    let per_seed = c
        .efficiency_ratio_gpu_per_seed
        .map_or("–".into(), |st| format!("{}, {}..{}", pm(&st, ratio), ratio(st.min), ratio(st.max)));
    let guide = num.map_or("–".into(), |n| pm(&n.guide_ms_total, |v| format!("{v:.1}")));
    let floor_share = s.reference_floor.zip(den).map(|(f, d)| 100.0 * f.mse / d.final_mse.mean);
    let _ = writeln!(
        out,
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
        s.scene,
        c.pair,
        ratio_ci(c.efficiency_ratio_gpu, c.efficiency_ratio_gpu_ci),
        per_seed,
        ratio_ci(c.efficiency_ratio_wall, c.efficiency_ratio_wall_ci),
        ratio_ci(c.mse_ratio, c.mse_ratio_ci),
        opt(poster_mse, ratio),
        opt(fps, ratio),
        opt(poster_fps, ratio),
        guide,
        opt(floor_share, |p| format!("{p:.1}%")),
        ratio_ci(c.efficiency_ratio_gpu_corrected, c.efficiency_ratio_gpu_corrected_ci),
        ratio_ci(c.mse_ratio_corrected, c.mse_ratio_corrected_ci),
    );
}

/// Non-finite pixels, where a mode had any.
fn warnings(out: &mut String, summary: &Summary) {
    let warnings: Vec<String> = summary
        .scenes
        .iter()
        .flat_map(|s| Mode::ALL.into_iter().filter_map(move |m| s.mode(m).map(|ms| (s, ms))))
        .filter(|(_, m)| m.nonfinite_max > 0)
        .map(|(s, m)| {
            format!(
                "- **{} {}**: up to {} non-finite pixels in a frame ({} at the last frame, all seeds); they are left out of the error columns.",
                s.scene, m.mode, m.nonfinite_max, m.nonfinite_final
            )
        })
        .collect();
    if !warnings.is_empty() {
        let _ = writeln!(out, "## Warnings\n\n{}\n", warnings.join("\n"));
    }
}

/// Each scene's plots and images, then the data files.
fn figures(out: &mut String, links: &ReportLinks) {
    for s in &links.scenes {
        let _ = writeln!(out, "## {}\n", s.scene);
        for f in s.plots.iter().chain(&s.images) {
            let _ = writeln!(out, "![{}]({})\n\n*{}*\n", f.caption, f.path, f.caption);
        }
    }
    if !links.data.is_empty() {
        let _ = writeln!(out, "## Data\n");
        for d in &links.data {
            let _ = writeln!(out, "- [{}]({})", d.caption, d.path);
        }
        out.push('\n');
    }
}

/// One line per scene and pair: the efficiency ratio under every metric, each named.
fn headline(out: &mut String, summary: &Summary) {
    let lines: Vec<String> = summary
        .scenes
        .iter()
        .flat_map(|s| s.comparisons.iter().filter(|c| !c.by_metric.is_empty()).map(move |c| (s, c)))
        .map(|(s, c)| {
            let each: Vec<String> = c
                .by_metric
                .iter()
                .map(|m| {
                    format!(
                        "{} with {}",
                        ratio_ci(m.efficiency_ratio_gpu, m.efficiency_ratio_gpu_ci),
                        m.metric.label()
                    )
                })
                .collect();
            format!("- **{}**, {}: {}", s.scene, c.pair, each.join("; "))
        })
        .collect();
    if lines.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "## Headline\n\nEfficiency ratio of each pair num / den at equal GPU time, (err_den x t_den) / \
         (err_num x t_num), under each error metric, with its 95 % confidence interval over seeds in \
         brackets; above 1, num is the more efficient (for vct/unguided: the poster's guide pays for its \
         cost). The figure depends on the metric, so no one of them is the answer.\n\n{}\n",
        lines.join("\n")
    );
}

fn metric_row(out: &mut String, m: &MetricComparison) {
    let _ = writeln!(
        out,
        "| {} | {} | {} | {} | {} | {} | {} |",
        m.metric.label(),
        pm(&m.final_den, sig3),
        pm(&m.final_num, sig3),
        ratio_ci(m.efficiency_ratio_gpu, m.efficiency_ratio_gpu_ci),
        ratio_ci(m.error_ratio, m.error_ratio_ci),
        corrected_ci(m, m.efficiency_ratio_gpu_corrected, m.efficiency_ratio_gpu_corrected_ci),
        corrected_ci(m, m.error_ratio_corrected, m.error_ratio_corrected_ci),
    );
}

/// A floor-corrected ratio, or why there is none.
fn corrected_ci(m: &MetricComparison, v: Option<f64>, ci: Option<Interval>) -> String {
    match (m.metric, v) {
        (ErrorMetric::Flip, _) => "– (no additive floor)".into(),
        (_, None) => "–".into(),
        _ => ratio_ci(v, ci),
    }
}

/// Per scene and pair, the table of ratios under each error metric.
fn by_metric(out: &mut String, summary: &Summary) {
    let tables: Vec<(&SceneSummary, &Comparison)> = summary
        .scenes
        .iter()
        .flat_map(|s| s.comparisons.iter().filter(|c| !c.by_metric.is_empty()).map(move |c| (s, c)))
        .collect();
    if tables.is_empty() {
        return;
    }
    let _ = writeln!(out, "## Efficiency by error metric\n");
    let _ = writeln!(
        out,
        "Each pair num/den under each metric, over the seeds run in both modes, at the last frame \
         where both have the metric. Final errors are mean ± standard deviation over seeds; efficiency \
         ratio = (err_den x t_den) / (err_num x t_num) with GPU time, error ratio = err_num / err_den; FLIP \
         and the intervals are described above. A floor-corrected ratio subtracts the reference's noise \
         floor of that metric from both modes' error (first-order for relMSE and sRGB MSE).\n"
    );
    for (s, c) in tables {
        metric_table(out, s, c);
    }
}

/// One scene's and pair's table of [`by_metric`].
fn metric_table(out: &mut String, s: &SceneSummary, c: &Comparison) {
    let (p, num, den) = (c.pair, c.pair.num, c.pair.den);
    let _ = writeln!(out, "### {}: {p}\n", s.scene);
    let _ = writeln!(
        out,
        "| Metric | Final error, {den} | Final error, {num} | Efficiency ratio {p} (GPU time) [95 % CI] | Error ratio {p} [95 % CI] | Efficiency ratio, floor-corrected [95 % CI] | Error ratio, floor-corrected [95 % CI] |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(7));
    for m in &c.by_metric {
        metric_row(out, m);
    }
    out.push('\n');
}

/// Writes [`render_report`] to `path` atomically.
pub fn write_report(path: &Path, summary: &Summary, links: &ReportLinks) -> Result<(), ImageError> {
    let text = render_report(summary, links);
    write_atomically(path, |tmp| {
        std::fs::write(tmp, text.as_bytes()).map_err(|e| ImageError::Io { path: tmp.into(), source: e })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poster_lookup_and_numbers() {
        assert_eq!(poster_result("cornell-wall", Mode::Vct).unwrap().mse, 0.039);
        assert_eq!(poster_result("Under_Water", Mode::Unguided).unwrap().fps, 15.4);
        assert!(poster_result("sponza", Mode::Vct).is_none());
        assert!(poster_result("cornell-wall", Mode::Learn).is_none(), "the poster has no learning guide");
    }

    #[test]
    fn number_format() {
        assert_eq!(sig3(0.044), "0.0440");
        assert_eq!(sig3(1.234e-5), "1.23e-5");
        assert_eq!(sig3(26.34), "26.3");
        assert_eq!(sig3(f64::NAN), "n/a");
        assert_eq!(sig2(0.03924), "0.039");
        assert_eq!(sig2(0.0), "0");
        assert_eq!(sig2(1.5e-5), "1.5e-5");
        assert_eq!(relative_link(Path::new("results"), Path::new("results/plots/a.png")), "plots/a.png");
    }
}
