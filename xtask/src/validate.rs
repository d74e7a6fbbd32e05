//! `cargo xtask validate`: guided == unguided on the real pipeline, with a stated power.
//!
//! The guide only changes which directions the path tracer samples and it divides by the exact
//! mixture pdf, so the guided and the unguided estimators have the same expectation. This
//! command checks that on the shipped scenes with everything real: the VCT guide built by the
//! GPU passes (alpha 0.5, emitters in the records by `EmitterPolicy::Auto`, as `reproduce`
//! uses them) and the scene's own max depth (66 for both shipped scenes). With `--guide learn`
//! the guided side is the learning guide: it first learns for `--learn-frames` frames that are
//! not measured, then keeps learning after every measured frame. Each of its frames is then an
//! unbiased estimate given the frames before it (the guide it samples depends only on them),
//! so the per-frame means are a martingale-difference sequence around the true mean, and the
//! z test below holds as it does for independent frames.
//!
//! Protocol, fixed before looking at any image:
//! - **Regions**: the whole image and its four quadrants (rows and columns split at the middle).
//!   The statistic of a region is the mean Rec. 709 luminance of its pixels.
//! - **Variance**: each frame (one path per pixel) is read back alone, so every region mean is
//!   estimated from independent per-frame means and its variance from their spread (with
//!   independent pixel positions, `PixelSampler::Independent`: the stratified sampler's
//!   frames are correlated). This
//!   holds however the RNG correlates pixels within a frame, and it gives the variance of the
//!   luminance, which the per-channel sums of squares of the accumulation cannot (they lack
//!   the cross-channel covariances).
//! - **Equal time**: the two renderers take turns, the one with less path-tracing GPU time so
//!   far renders the next frame, until unguided has `--spp` frames and guided has spent at
//!   least as much time. Both see the same machine load. The guide's build is not in the
//!   budget: it is a fixed cost of the scene (seconds on lavapipe) that does not scale with
//!   the image, so charging it to a 128 x 128 image would say nothing about the estimator.
//! - **Test**: per region a two-sided z test of guided - unguided; the family of regions is at
//!   level 0.01 with the Šidák per-test level.
//! - **Power**: the smallest relative bias of a region mean that the test detects with 80 %
//!   probability, `(z_{1 - a / 2} + z_{0.8}) * sqrt(var_u + var_g) / mean`, from the measured
//!   variances. The run fails when the whole image's exceeds the scene's `--targets` entry, so
//!   a run without the power it claims cannot pass.

use crate::cli::GuideMode;
use crate::guide::{Attached, Builder, EmitterPolicy, GuideOptions};
use anyhow::Result;
use std::process::ExitCode;

/// Family-wise level of the tests of one scene.
pub const FAMILY_LEVEL: f64 = 0.01;
/// Probability of detecting a bias of the stated size.
pub const POWER: f64 = 0.8;
/// Fewest unguided frames of a run.
pub const MIN_SPP: u32 = 100;

#[derive(clap::Args, Clone)]
pub struct ValidateArgs {
    /// Scene names (scenes/<name>.glb) or files, comma-separated.
    #[arg(long, default_value = "cornell-wall,underwater")]
    pub scenes: String,
    /// Unguided samples per pixel; guided gets the same path-tracing GPU time. The default
    /// reaches the default targets with margin (README: about 7 min on lavapipe, 2 cores).
    #[arg(long, default_value_t = 800)]
    pub spp: u32,
    /// Image side (square). On lavapipe a frame has a fixed cost of some 12 ms, so 128 x 128
    /// gets several times more samples per second than 32 x 32.
    #[arg(long, default_value_t = 128)]
    pub size: u32,
    /// Probability of sampling the guide at a vertex with a non-empty record.
    #[arg(long, default_value_t = 0.5)]
    pub alpha: f32,
    /// Emitters' own radiance in the guide: auto (on when the scene has a dielectric), on, off.
    #[arg(long, value_enum, default_value_t = EmitterPolicy::Auto)]
    pub guide_emitters: EmitterPolicy,
    /// Largest relative bias of the image mean that may go undetected (at 80 % power), per
    /// scene as NAME=F, comma-separated; a scene not listed has no power requirement.
    #[arg(long, default_value = "cornell-wall=0.01,underwater=0.03")]
    pub targets: String,
    /// A fixed guided sample count instead of equal time: the run is then the same bits every
    /// time (the schedule no longer follows the clock), so CI cannot fail by the chance of
    /// timing. Set it to what equal time gives (`validate` prints it).
    #[arg(long)]
    pub guided_spp: Option<u32>,
    /// Seed of the unguided renderer; the guided one uses the next.
    #[arg(long, default_value_t = 7)]
    pub seed: u32,
    /// The guided side: the VCT records, or the learning guide.
    #[arg(long, value_enum, default_value_t = GuideMode::Vct)]
    pub guide: GuideMode,
    /// With --guide learn: frames the guide learns from before measuring starts.
    #[arg(long, default_value_t = 8)]
    pub learn_frames: u32,
}

pub fn run(args: &ValidateArgs) -> Result<ExitCode> {
    // Fewer frames would make the variance estimates, and the normal approximation of the
    // z statistic, too rough for the stated level and power.
    if args.spp < MIN_SPP || args.size < 2 {
        let msg = format!("validate needs --spp >= {MIN_SPP} and --size >= 2");
        return Err(crate::cli::BadArgument(msg).into());
    }
    if args.guide == GuideMode::Off {
        return Err(crate::cli::BadArgument(
            "validate compares a guide with unguided: --guide vct or learn".into(),
        )
        .into());
    }
    let targets = parse_targets(&args.targets)?;
    let ctx = gpu::GpuContext::new()?;
    eprintln!("adapter: {}", ctx.info);
    let builder = Builder::new(&ctx, args.guide_emitters)?;
    let mut failures = Vec::new();
    for s in args.scenes.split(',') {
        let path = crate::scenes::scene_path(s.trim());
        let name = crate::scenes::scene_name(&path);
        let target = targets.iter().find(|(n, _)| *n == name).map(|(_, t)| *t);
        let v = validate_scene(&ctx, &builder, &path, args)?;
        print!("{}", v.table(&name, target));
        failures.extend(v.failures(&name, target));
    }
    if failures.is_empty() {
        println!("validate: pass");
        return Ok(ExitCode::SUCCESS);
    }
    for f in &failures {
        println!("validate: FAIL: {f}");
    }
    Ok(ExitCode::from(1))
}

/// A rectangle of pixels, `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug)]
struct Region {
    name: &'static str,
    x: (u32, u32),
    y: (u32, u32),
}

/// The whole image and its quadrants (row 0 is the top of the image).
fn regions(w: u32, h: u32) -> Vec<Region> {
    let (mx, my) = (w / 2, h / 2);
    let r = |name, x, y| Region { name, x, y };
    vec![
        r("image", (0, w), (0, h)),
        r("top left", (0, mx), (0, my)),
        r("top right", (mx, w), (0, my)),
        r("bottom left", (0, mx), (my, h)),
        r("bottom right", (mx, w), (my, h)),
    ]
}

impl Region {
    fn mean(&self, lum: &[f64], w: u32) -> f64 {
        let mut s = 0.0;
        for y in self.y.0..self.y.1 {
            let row = (y * w) as usize;
            s += lum[row + self.x.0 as usize..row + self.x.1 as usize].iter().sum::<f64>();
        }
        s / ((self.x.1 - self.x.0) * (self.y.1 - self.y.0)) as f64
    }
}

/// Running mean and sum of squared deviations (Welford), in f64.
#[derive(Clone, Copy, Debug, Default)]
struct Moments {
    n: f64,
    mean: f64,
    m2: f64,
}

impl Moments {
    fn push(&mut self, x: f64) {
        self.n += 1.0;
        let d = x - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (x - self.mean);
    }

    /// Variance of the mean of the pushed values.
    fn var_of_mean(&self) -> f64 {
        self.m2 / (self.n - 1.0) / self.n
    }
}

/// One estimator's renderer, its guide, and what it has measured so far.
struct Side<'a> {
    r: tracer::Renderer<'a>,
    guide: Option<Attached>,
    moments: Vec<Moments>,
    ms: f64,
    nonfinite: u64,
}

impl<'a> Side<'a> {
    fn new(r: tracer::Renderer<'a>, regions: usize) -> Self {
        Side { r, guide: None, moments: vec![Moments::default(); regions], ms: 0.0, nonfinite: 0 }
    }

    /// One frame, and the learner's update after it.
    fn frame(&mut self) -> Result<tracer::FrameStats> {
        if let Some(g) = &self.guide {
            g.before_frame(&mut self.r);
        }
        let f = self.r.render_frame()?;
        if let Some(g) = &mut self.guide {
            g.after_frame(self.r.context(), &f)?;
        }
        Ok(f)
    }

    /// Renders one frame on its own (the accumulation cleared before it, the frame index
    /// continuing the sequence) and adds its region means.
    fn step(&mut self, regions: &[Region]) -> Result<()> {
        self.r.restart_at(self.r.next_frame());
        let f = self.frame()?;
        self.ms += f.gpu_ms;
        self.nonfinite += f.nonfinite as u64;
        let acc = self.r.accumulation()?;
        let lum: Vec<f64> = acc.sum.iter().map(|c| luminance(*c)).collect();
        for (m, reg) in self.moments.iter_mut().zip(regions) {
            m.push(reg.mean(&lum, acc.width));
        }
        Ok(())
    }

    fn frames(&self) -> u32 {
        self.moments[0].n as u32
    }
}

fn luminance(c: [f32; 3]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// What one scene's run measured.
struct SceneValidation {
    size: u32,
    max_depth: u32,
    guide_ms: f64,
    regions: Vec<Region>,
    unguided: (Vec<Moments>, f64, u64),
    guided: (Vec<Moments>, f64, u64),
}

fn validate_scene(
    ctx: &gpu::GpuContext,
    builder: &Builder,
    path: &std::path::Path,
    args: &ValidateArgs,
) -> Result<SceneValidation> {
    let scene = scene::load(path, &Default::default())?;
    let n = args.size;
    let settings = |seed| {
        let mut s = tracer::RenderSettings::new(n, n, scene.settings.max_depth);
        s.seed = seed;
        // The protocol's variance is the spread of per-frame means, which needs independent
        // frames; the stratified sampler's frames are not (its own tests are in gpu_sampling).
        s.pixels = tracer::PixelSampler::Independent;
        s
    };
    let regions = regions(n, n);
    let mut u = Side::new(tracer::Renderer::new(ctx, &scene, settings(args.seed))?, regions.len());
    let mut g = Side::new(tracer::Renderer::new(ctx, &scene, settings(args.seed + 1))?, regions.len());
    let opts = GuideOptions {
        mode: args.guide,
        alpha: args.alpha,
        emitters: args.guide_emitters,
        cosine: false,
        cosine_product: true,
        bootstrap: true,
        // The guided kernel is what this validates, in every frame.
        always_guide: true,
    };
    g.guide = crate::guide::attach_with(ctx, builder, &scene, &mut g.r, opts)?;
    let guide_ms = g.guide.as_ref().map_or(0.0, |a| a.built.ms);
    if args.guide == GuideMode::Learn {
        for _ in 0..args.learn_frames {
            g.frame()?;
        }
    }
    let bar = crate::progress(args.spp as u64, "unguided spp");
    bar.set_message(crate::scenes::scene_name(path));
    // Equal time: the one behind in GPU time renders next. A fixed guided count alternates
    // by frames instead, so the schedule (and so the bits) do not depend on the clock.
    let guided_done = |g: &Side, u: &Side| match args.guided_spp {
        Some(n) => g.frames() >= n,
        None => g.ms >= u.ms && u.frames() >= args.spp,
    };
    while u.frames() < args.spp || !guided_done(&g, &u) {
        let u_behind = match args.guided_spp {
            Some(n) => u.frames() * n <= g.frames() * args.spp,
            None => u.ms <= g.ms,
        };
        if u.frames() < args.spp && (u_behind || guided_done(&g, &u)) {
            u.step(&regions)?;
            bar.inc(1);
        } else {
            g.step(&regions)?;
        }
    }
    bar.finish_and_clear();
    Ok(SceneValidation {
        size: n,
        max_depth: scene.settings.max_depth,
        guide_ms,
        regions,
        unguided: (u.moments, u.ms, u.nonfinite),
        guided: (g.moments, g.ms, g.nonfinite),
    })
}

/// One region's comparison.
struct Comparison {
    z: f64,
    /// Relative bias of the region mean detected with probability `POWER`.
    detectable: f64,
}

impl SceneValidation {
    fn tests(&self) -> usize {
        self.regions.len()
    }

    /// The two-sided bound on |z| of each test.
    fn z_bound(&self) -> f64 {
        normal_quantile(1.0 - gpu::stats::sidak(FAMILY_LEVEL, self.tests()) / 2.0)
    }

    fn compare(&self, i: usize) -> Comparison {
        let (u, g) = (self.unguided.0[i], self.guided.0[i]);
        let se = (u.var_of_mean() + g.var_of_mean()).sqrt();
        let mean = 0.5 * (u.mean + g.mean);
        Comparison {
            z: match (se > 0.0, g.mean == u.mean) {
                (true, _) => (g.mean - u.mean) / se,
                (false, true) => 0.0,
                (false, false) => f64::INFINITY,
            },
            detectable: (self.z_bound() + normal_quantile(POWER)) * se / mean,
        }
    }

    /// The per-frame relative variance of the image mean, `frames * var / mean^2`: what
    /// sizes the budget (the detectable bias falls as `sqrt` of it over the frames).
    fn relative_frame_variance(m: &Moments) -> f64 {
        m.n * m.var_of_mean() / (m.mean * m.mean)
    }

    fn table(&self, name: &str, target: Option<f64>) -> String {
        let (u, g) = (&self.unguided, &self.guided);
        let mut s = format!(
            "{name}: {n}x{n}, max depth {d}; unguided {} spp in {:.1} s, guided {} spp in {:.1} s \
             (GPU path tracing; guide build {:.1} s not counted); {} tests at family level {FAMILY_LEVEL} \
             (Šidák), |z| bound {:.3}\n",
            u.0[0].n,
            u.1 / 1e3,
            g.0[0].n,
            g.1 / 1e3,
            self.guide_ms / 1e3,
            self.tests(),
            self.z_bound(),
            n = self.size,
            d = self.max_depth,
        );
        s += &format!(
            "  {:<13} {:>24} {:>24} {:>7} {:>16}\n",
            "region", "unguided mean ± se", "guided mean ± se", "z", "detectable (80%)"
        );
        for (i, reg) in self.regions.iter().enumerate() {
            let c = self.compare(i);
            let pm = |m: &Moments| format!("{:.5e} ± {:.1e}", m.mean, m.var_of_mean().sqrt());
            s += &format!(
                "  {:<13} {:>24} {:>24} {:>7.2} {:>15.2}%\n",
                reg.name,
                pm(&u.0[i]),
                pm(&g.0[i]),
                c.z,
                100.0 * c.detectable
            );
        }
        let (ru, rg) = (Self::relative_frame_variance(&u.0[0]), Self::relative_frame_variance(&g.0[0]));
        s += &format!(
            "  per-frame relative variance of the image mean: unguided {ru:.3e}, guided {rg:.3e}; \
             ms per frame: unguided {:.2}, guided {:.2}\n",
            u.1 / u.0[0].n,
            g.1 / g.0[0].n
        );
        let d = self.compare(0).detectable;
        s += &format!("  detects a {:.2}% bias of the image mean with 80% power", 100.0 * d);
        match target {
            Some(t) => {
                let need = (u.0[0].n * (d / t).powi(2)).ceil();
                s += &format!(
                    "; target {:.2}% (about {need} unguided spp would reach it exactly)\n",
                    100.0 * t
                )
            }
            None => s += "; no target\n",
        }
        s
    }

    fn failures(&self, name: &str, target: Option<f64>) -> Vec<String> {
        let mut f = Vec::new();
        for (side, (_, _, bad)) in [("unguided", &self.unguided), ("guided", &self.guided)] {
            if *bad > 0 {
                f.push(format!("{name}: {bad} {side} samples were NaN or infinite"));
            }
        }
        for (i, reg) in self.regions.iter().enumerate() {
            let c = self.compare(i);
            if c.z.is_nan() || c.z.abs() >= self.z_bound() {
                f.push(format!(
                    "{name}: {}: guided and unguided differ, z = {:.2} (bound {:.3})",
                    reg.name,
                    c.z,
                    self.z_bound()
                ));
            }
        }
        let d = self.compare(0).detectable;
        if let Some(t) = target.filter(|t| d.is_nan() || d > *t) {
            f.push(format!(
                "{name}: underpowered: detects a {:.2}% bias of the image mean, the target is {:.2}%",
                100.0 * d,
                100.0 * t
            ));
        }
        f
    }
}

/// `NAME=F,NAME=F`.
fn parse_targets(s: &str) -> Result<Vec<(String, f64)>> {
    let bad = || crate::cli::BadArgument(format!("--targets must be NAME=F,NAME=F with F > 0, got '{s}'"));
    let mut v = Vec::new();
    for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
        let (n, t) = item.split_once('=').ok_or_else(bad)?;
        let t: f64 = t.trim().parse().map_err(|_| bad())?;
        if t.is_nan() || t <= 0.0 {
            return Err(bad().into());
        }
        v.push((n.trim().to_string(), t));
    }
    Ok(v)
}

/// The standard normal quantile.
pub fn normal_quantile(p: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    Normal::standard().inverse_cdf(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantiles_match_the_tables() {
        for (p, z) in
            [(0.5, 0.0), (0.8, 0.841_621_2), (0.975, 1.959_964_0), (0.995, 2.575_829_3), (1e-4, -3.719_016_5)]
        {
            assert!((normal_quantile(p) - z).abs() < 1e-6, "{p}: {} vs {z}", normal_quantile(p));
        }
    }

    #[test]
    fn regions_split_the_image_into_quadrants() {
        let r = regions(5, 4);
        let area = |r: &Region| (r.x.1 - r.x.0) * (r.y.1 - r.y.0);
        assert_eq!(area(&r[0]), 20);
        assert_eq!(r[1..].iter().map(area).sum::<u32>(), 20);
        let lum: Vec<f64> = (0..20).map(|i| i as f64).collect();
        assert_eq!(r[0].mean(&lum, 5), 9.5);
        assert_eq!(r[1].mean(&lum, 5), 3.0);
    }
}
