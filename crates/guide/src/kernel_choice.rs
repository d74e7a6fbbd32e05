//! Frame by frame, whether a learning renderer samples its guide or runs the unguided kernel.
//!
//! # Why
//!
//! The guide costs time in every frame it is used, even where it removes no variance: on
//! lavapipe the learning kernel with alpha 0 in every voxel still took 1.16-1.19 unguided
//! frames (cornell-wall, 1024²), a cost of the kernel itself, not of its untaken branches.
//! A per-voxel alpha cannot remove that cost; only another kernel can. So the choice is also
//! made per frame, between the two kernels, by what each measurably delivers: the frame's
//! variance ([`tracer::FrameStats::variance`], estimated without a reference) times its cost.
//!
//! # Unbiased
//!
//! Both kernels are unbiased estimators of the same image, and the choice for frame `k` depends
//! only on frames before it, so each frame's expectation given the past is the image and the
//! mean of all frames stays unbiased (the argument of the learning guide, § 3.10).
//!
//! # The rule
//!
//! Both kernels are compared on the same tiles of the image (the renderer's dispatches,
//! [`tracer::Renderer::set_tiles_guided`]), by per-tile variance sums and per-tile times:
//!
//! - The first frame samples the guide everywhere (its prior starts learning at once).
//! - **Probes.** The unguided kernel is measured on about one tile in seven
//!   (`PROBE_STRIDE`), not on a whole frame: where the guide pays, an unguided frame is
//!   expensive (one of 30 under water adds about 10 % to the image's variance, from
//!   per-sample variances of 52 unguided against 12 guided at 384²), a probe a seventh of
//!   that. There are two probes, in frames 2 and 3, on different tile sets, so that neither
//!   one frame's outliers nor one part of the image decides; each probe's tiles run the guide
//!   in the other probe's frame, so both kernels are measured on them. A kernel's first frame
//!   gives its variance but not its time, since the driver may compile the pipeline in its
//!   first dispatch (lavapipe does), so the second probe gives the unguided time. Without
//!   per-tile times (no timestamps) or with one tile, a probe is a whole frame, and whole
//!   guided frames come between them. (The accumulation's first frame has no estimate: no
//!   earlier mean.)
//! - The kernel with the lower `variance x time` over the tiles that have both estimates then
//!   runs the whole frame: the guided one's from the latest half of the frames in which it
//!   ran anywhere (it improves as it learns), the unguided one's from all of its own, since it
//!   does not change. The learner's update counts in the guided frames' time, shared by pixels.
//!   Times are medians, and an unguided time is divided by its frame's pace (its guided
//!   tiles' time over their typical time in their other frames), so that a probe in a slow
//!   spell of the machine does not decide.
//! - **A close call.** While the guide wins by less than `UNDECIDED_Z` standard errors of the
//!   comparison (the jackknife over the compared tiles), the unguided kernel probes on, on
//!   the next tile set: the two probes give it one frame per compared tile, and where the two
//!   kernels are close that frame alone had decided the render. A probe then costs a seventh
//!   of a frame times a small margin.
//! - **The guide's own probes.** The guided kernel runs in at least `ceil(sqrt(k))` of the
//!   first `k` frames. It is the only one that learns, so its estimate goes stale and it needs
//!   samples to improve; the share `sqrt(k) / k` goes to 0, so in a long render a guide that
//!   does not pay costs nothing in the limit. While it loses, these frames are probes too: the
//!   guide on one tile in seven, a different set each time, and the unguided kernel elsewhere.
//!   Where the guide did not pay, whole guided frames for exploration were most of what it
//!   cost: on cornell-wall and door-ajar (1024², 30 frames) the guided kernel's work fell from
//!   about 7.7 frames to 3.1, and learn's efficiency against unguided in the committed run
//!   rose from 0.93 to 0.96 and from 0.92 to 0.97. In exchange it learns more slowly there,
//!   from a seventh of the paths; a guide that learns to pay shows it in its probes' tiles,
//!   and once they outweigh the stale estimates of the others it runs everywhere again
//!   (`a_guide_that_learns_in_its_probes_takes_over`).
//!
//! No constant of the rule is a scene's: it compares what the two kernels measure.

/// One tile of one frame as the choice saw it.
#[derive(Clone, Copy, Debug)]
struct Sample {
    guided: bool,
    /// The tile's variance sum and its pixels with an earlier mean (0 in the first frame).
    variance_sum: f64,
    pixels: f64,
    /// The tile's time; `None` in the first frame that ran this kernel, whose first dispatch
    /// can include the driver's compilation of the pipeline (lavapipe compiles on first use).
    ms: Option<f64>,
}

/// The record of frames so far, per tile, and the choice for the next frame.
#[derive(Clone, Debug, Default)]
pub struct KernelChoice {
    /// `tiles[t]`: tile `t`'s samples, one per frame.
    tiles: Vec<Vec<Sample>>,
    /// Whether a tile's time is its own (timestamps); else the probe is a whole frame.
    tile_times: bool,
}

/// Frames that run the unguided kernel on the probe tiles while the guide is winning: two, on
/// different tiles, so that neither one frame's outliers nor one part of the image decide.
const PROBES: usize = 2;
/// A guide that wins by less than this many standard errors of the comparison (about 95 %
/// two-sided) has not yet won clearly: the unguided kernel probes on.
const UNDECIDED_Z: f64 = 2.0;
/// One tile in this many is a probe tile (one in as many as there are, with fewer tiles).
const PROBE_STRIDE: usize = 7;

impl KernelChoice {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the frame just rendered: its tiles' kernels, variance sums and times, and the
    /// learner's update after it, shared by pixels among all the frame's tiles, since that is
    /// what it costs each tile of a whole guided frame: the update costs the same whether one
    /// tile in seven trained or all of them, and a probe's few tiles must not carry all of it.
    pub fn record(&mut self, frame: &tracer::FrameStats, learn_ms: f64) {
        if self.tiles.len() != frame.tiles.len() {
            self.tiles = vec![Vec::new(); frame.tiles.len()];
        }
        self.tile_times = frame.tiles.iter().all(|t| t.ms.is_some());
        let all_pixels: f64 = frame.tiles.iter().map(|t| t.variance_pixels.max(1.0)).sum();
        let share = frame.tiles.len() as f64;
        let ran_before = |g: bool| self.tiles.iter().flatten().any(|s| s.guided == g);
        let timed = [ran_before(false), ran_before(true)];
        for (samples, t) in self.tiles.iter_mut().zip(&frame.tiles) {
            let learn = if t.guided { learn_ms * t.variance_pixels.max(1.0) / all_pixels } else { 0.0 };
            let ms = timed[t.guided as usize].then(|| t.ms.unwrap_or(frame.gpu_ms / share) + learn);
            samples.push(Sample {
                guided: t.guided,
                variance_sum: t.variance_sum,
                pixels: t.variance_pixels,
                ms,
            });
        }
    }

    /// Per tile, whether it samples the guide in the next frame of a renderer with `tiles`
    /// tiles.
    pub fn next(&self, tiles: usize) -> Vec<bool> {
        let all = |g: bool| vec![g; tiles];
        let frames = self.frames();
        let k = frames + 1;
        if frames == 0 || self.tiles.len() != tiles {
            return all(true);
        }
        // Probes on a share of the tiles need a time per tile and more than one tile; without
        // them a probe is a whole frame.
        let tile_probes = self.tile_times && tiles > 1;
        let stride = PROBE_STRIDE.min(tiles);
        // Probe j's tiles: one in `stride`, a different set for each j.
        let probe_set = |j: usize| (0..tiles).map(move |t| t % stride == (tiles / 2 + j) % stride);
        let unguided_probe = |j: usize| -> Vec<bool> {
            if !tile_probes { all(false) } else { probe_set(j).map(|p| !p).collect() }
        };
        let guided_probe =
            |j: usize| -> Vec<bool> { if !tile_probes { all(true) } else { probe_set(j).collect() } };
        // Frames in which some tile ran unguided: the probes, or frames the unguided kernel won
        // (after which it needs no probe); and frames in which some tile sampled the guide.
        let unguided_frames = frames - self.guided_frames();
        let explored = self.explored_frames();
        let probes_due = unguided_frames < PROBES;
        let (by_variance, by_time) = (self.compared(|s| s.pixels > 0.0), self.compared(|s| s.ms.is_some()));
        if by_variance.is_empty() {
            // No tile has an estimate of both kernels yet. Tile probes go on other tiles each
            // time, so the previous probe's tiles run guided meanwhile and both kernels are
            // measured on them; whole-frame probes alternate with whole guided frames.
            return if self.unguided_estimates() == 0 {
                unguided_probe(0)
            } else if tile_probes && probes_due {
                unguided_probe(unguided_frames)
            } else {
                all(true)
            };
        }
        if explored < (k as f64).sqrt().ceil() as usize {
            return guided_probe(explored);
        }
        let next_probe = || {
            if tile_probes || self.probes_measured() { unguided_probe(unguided_frames) } else { all(true) }
        };
        if by_time.is_empty() {
            // The unguided kernel's first frame is not timed: probe again before comparing.
            return if probes_due { next_probe() } else { all(true) };
        }
        let estimates = trimmed(by_variance.iter().map(|&t| self.tile_estimate(t)).collect());
        let time_ratio = self.time(&by_time, true) / self.time(&by_time, false);
        let (log_ratio, spread) = log_efficiency_ratio(&estimates, time_ratio);
        if log_ratio <= 0.0 {
            // The guide wins; while that is not clear from the tiles, the unguided kernel
            // probes on.
            let undecided = log_ratio > -UNDECIDED_Z * spread;
            if probes_due || (undecided && tile_probes) { next_probe() } else { all(true) }
        } else {
            all(false)
        }
    }

    /// How many frames sampled the guide in every tile, and how many ran unguided in some.
    pub fn counts(&self) -> (usize, usize) {
        (self.guided_frames(), self.frames() - self.guided_frames())
    }

    fn frames(&self) -> usize {
        self.tiles.first().map_or(0, Vec::len)
    }

    /// Frames in which every tile sampled the guide.
    fn guided_frames(&self) -> usize {
        (0..self.frames()).filter(|&f| self.tiles.iter().all(|s| s[f].guided)).count()
    }

    /// Frames in which some tile sampled the guide (so the learner trained).
    fn explored_frames(&self) -> usize {
        (0..self.frames()).filter(|&f| self.tiles.iter().any(|s| s[f].guided)).count()
    }

    /// The guided kernel's work so far in whole frames: its tiles' share of each frame, summed.
    pub fn guided_share(&self) -> f64 {
        let tiles = self.tiles.len().max(1) as f64;
        (0..self.frames()).map(|f| self.tiles.iter().filter(|s| s[f].guided).count() as f64 / tiles).sum()
    }

    /// Tiles where both kernels have a sample that `has` accepts (the guided kernel's in its
    /// recent frames, [`Self::samples`]).
    fn compared(&self, has: impl Fn(&Sample) -> bool) -> Vec<usize> {
        (0..self.tiles.len())
            .filter(|&t| [true, false].iter().all(|&g| !self.samples(t, g, &has).is_empty()))
            .collect()
    }

    fn unguided_estimates(&self) -> usize {
        self.tiles.iter().flatten().filter(|s| !s.guided && s.pixels > 0.0).count()
    }

    /// The last probe's tiles have a guided estimate after it: the next whole-frame probe may
    /// go.
    fn probes_measured(&self) -> bool {
        self.tiles.iter().all(|s| match s.iter().rposition(|x| !x.guided) {
            Some(i) => s[i + 1..].iter().any(|x| x.guided && x.pixels > 0.0),
            None => true,
        })
    }

    /// One kernel's samples of tile `t` that `has` accepts: the guided kernel's in the latest
    /// half of the frames in which it ran anywhere (it improves as it learns), all of the
    /// unguided one's. Recent by the guide's frames, not by the tile's own: while the guide
    /// runs only in probes, a tile's own latest samples can be many frames old, and a guide
    /// that had learned to pay in frame 37 won the image back in frame 123 with the tiles' own
    /// latest halves, in frame 51 with this (`a_guide_that_learns_in_its_probes_takes_over`).
    fn samples(&self, t: usize, guided: bool, has: impl Fn(&Sample) -> bool) -> Vec<Sample> {
        let since = if guided { self.recent_guided_start() } else { 0 };
        self.tiles[t][since..].iter().copied().filter(|s| s.guided == guided && has(s)).collect()
    }

    /// The first frame of the latest half of the frames in which some tile sampled the guide.
    fn recent_guided_start(&self) -> usize {
        let explored: Vec<usize> =
            (0..self.frames()).filter(|&f| self.tiles.iter().any(|s| s[f].guided)).collect();
        explored.get(explored.len() / 2).copied().unwrap_or(0)
    }

    /// A kernel's per-sample variance on tile `t` (the median over its frames) and the tile's
    /// pixels. The median, not the mean: one frame's estimate is a sum over the tile's pixels,
    /// and a single pixel's rare firefly can raise it tenfold (under water a guided frame read
    /// 625 among frames of 15, and the mean handed the image to the unguided kernel, with four
    /// times the variance, for the rest of the render).
    fn tile_variance(&self, t: usize, guided: bool) -> (f64, f64) {
        let used = self.samples(t, guided, |s| s.pixels > 0.0);
        let mut per_frame: Vec<f64> = used.iter().map(|s| s.variance_sum / (3.0 * s.pixels)).collect();
        let tile_pixels = used.iter().map(|s| s.pixels).sum::<f64>() / used.len() as f64;
        (median(&mut per_frame), tile_pixels)
    }

    /// Tile `t`'s variance estimates of both kernels, each once.
    fn tile_estimate(&self, t: usize) -> TileEstimate {
        let ((guided, pixels), (unguided, _)) = (self.tile_variance(t, true), self.tile_variance(t, false));
        TileEstimate { guided, unguided, pixels }
    }

    /// A kernel's time over `tiles`: the sum of the tiles' median times, each of the unguided
    /// kernel's divided by the pace of its frame.
    ///
    /// The unguided kernel runs in a probe's few tiles, once or twice a render, and this
    /// machine's pace wanders by 10-30 % between frames (other work on its cores): a probe
    /// that fell in a slow spell made the unguided kernel look dear for the rest of the render
    /// (cornell-wall, seed 0 of the committed run: the guide ran 27 of 30 frames at 1.15 times
    /// the unguided cost for the same variance). A probe frame's other tiles ran the guided
    /// kernel at that same moment, so their time against their own typical time measures the
    /// spell, and dividing it out compares the two kernels as if run side by side.
    fn time(&self, tiles: &[usize], guided: bool) -> f64 {
        if guided {
            return tiles.iter().map(|&t| self.typical_guided_ms(t, None).unwrap_or(0.0)).sum();
        }
        // Each frame's pace once, and only for frames that timed the unguided kernel: the pace
        // of a frame with guided tiles reads every tile's frames.
        let mut paces = std::collections::HashMap::new();
        let mut tile_time = |t: usize| -> f64 {
            let mut ms: Vec<f64> = (self.tiles[t].iter().enumerate())
                .filter(|(_, s)| !s.guided)
                .filter_map(|(f, s)| s.ms.map(|ms| ms / *paces.entry(f).or_insert_with(|| self.pace(f))))
                .collect();
            median(&mut ms)
        };
        tiles.iter().map(|&t| tile_time(t)).sum()
    }

    /// Tile `t`'s typical guided time: the median over the latest half of its timed guided
    /// frames (the guided kernel changes as it learns), leaving out frame `except`.
    fn typical_guided_ms(&self, t: usize, except: Option<usize>) -> Option<f64> {
        let timed: Vec<(usize, Sample)> = (self.tiles[t].iter().copied().enumerate())
            .filter(|(f, s)| s.guided && s.ms.is_some() && Some(*f) != except)
            .collect();
        let mut ms: Vec<f64> = timed[timed.len() / 2..].iter().filter_map(|(_, s)| s.ms).collect();
        (!ms.is_empty()).then(|| median(&mut ms))
    }

    /// How much slower than usual frame `f` ran: its timed guided tiles' time over their
    /// typical times in their other frames (a spell must not set its own measure: a probe
    /// decides after few guided frames); 1 for a frame without such tiles (a whole unguided
    /// frame).
    fn pace(&self, f: usize) -> f64 {
        let (mut now, mut usual) = (0.0, 0.0);
        for (t, s) in self.tiles.iter().enumerate() {
            let Some(ms) = s[f].ms.filter(|_| s[f].guided) else { continue };
            if let Some(typ) = self.typical_guided_ms(t, Some(f)) {
                now += ms;
                usual += typ;
            }
        }
        if now > 0.0 && usual > 0.0 { now / usual } else { 1.0 }
    }
}

/// One compared tile's per-sample variance of each kernel, and its pixels (the guided
/// kernel's count).
#[derive(Clone, Copy, Debug)]
struct TileEstimate {
    guided: f64,
    unguided: f64,
    pixels: f64,
}

/// The compared tiles without the two whose guided over unguided variance is the highest
/// and the lowest, when there are four or more: a symmetric trim. The per-frame median
/// protects a tile with several frames from a firefly, but the first comparison has one
/// guided frame per tile (frame 4 compares the probes' five tiles of 16), and one tile's
/// firefly (its estimate 40 times the rest) handed a paying guide's image to the unguided
/// kernel until that frame left the guide's recent half
/// (`one_firefly_tile_in_a_probe_frame_does_not_decide`; the rule before the guide's own
/// probes had the same weakness, one guided frame per tile at its first comparison).
fn trimmed(mut tiles: Vec<TileEstimate>) -> Vec<TileEstimate> {
    if tiles.len() < 4 {
        return tiles;
    }
    let ratio = |e: &TileEstimate| e.guided / e.unguided.max(f64::MIN_POSITIVE);
    tiles.sort_by(|a, b| ratio(a).total_cmp(&ratio(b)));
    tiles.pop();
    tiles.remove(0);
    tiles
}

/// `ln(guided variance x time / unguided variance x time)` over the compared tiles, their
/// variances pooled by pixels (below 0: the guide wins), and its standard error by the
/// jackknife over the tiles.
///
/// Why the spread: after the two probes the unguided kernel's estimate comes from one frame per
/// compared tile, and while the guide wins nothing refreshed it. Where the two are close, that
/// one frame could decide the render: on cornell-wall (guided variance about the unguided
/// one's, at 1.25 times the time) seed 0 of the run at 1f6dbd6 ran the guide everywhere up to
/// frame 12, seeds 1 and 2 only in frame 1 and the probes. The jackknife's error is that of the
/// pooled ratio itself, heavy tiles weighing as they do in it; a comparison within
/// `UNDECIDED_Z` errors of parity sends another unguided probe to other tiles. That costs
/// little exactly when it happens: a probe loses a seventh of a frame times the guide's margin,
/// which is then small. The guide's side needs no such rule: it has its own probes.
fn log_efficiency_ratio(tiles: &[TileEstimate], time_ratio: f64) -> (f64, f64) {
    let per_tile: Vec<(f64, f64)> =
        tiles.iter().map(|e| (e.guided * e.pixels, e.unguided * e.pixels)).collect();
    let (g, u) = per_tile.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let ln = |g: f64, u: f64| (g.max(f64::MIN_POSITIVE) / u.max(f64::MIN_POSITIVE)).ln() + time_ratio.ln();
    let n = per_tile.len() as f64;
    if per_tile.len() < 2 {
        return (ln(g, u), 0.0);
    }
    let leave_one_out: Vec<f64> = per_tile.iter().map(|&(x, y)| ln(g - x, u - y)).collect();
    let mean = leave_one_out.iter().sum::<f64>() / n;
    let spread = ((n - 1.0) / n * leave_one_out.iter().map(|x| (x - mean).powi(2)).sum::<f64>()).sqrt();
    (ln(g, u), spread)
}

/// The median (the mean of the middle two for an even count) of a non-empty list.
fn median(x: &mut [f64]) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 { x[n / 2] } else { 0.5 * (x[n / 2 - 1] + x[n / 2]) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tracer::{FrameStats, TileStats};

    /// A frame whose guided tiles have per-sample variance `v` and time `ms` per tile, the
    /// unguided ones 1 and 1; 1000 pixels a tile, none measured in the first frame.
    fn frame(kernels: &[bool], first: bool, (v, ms): (f64, f64), stamps: bool) -> FrameStats {
        let tiles: Vec<TileStats> = kernels
            .iter()
            .map(|&g| {
                let (tv, tms) = if g { (v, ms) } else { (1.0, 1.0) };
                let pixels = if first { 0.0 } else { 1000.0 };
                TileStats {
                    guided: g,
                    variance_sum: 3.0 * pixels * tv,
                    variance_pixels: pixels,
                    ms: stamps.then_some(tms),
                }
            })
            .collect();
        let gpu_ms = kernels.iter().map(|&g| if g { ms } else { 1.0 }).sum();
        FrameStats {
            gpu_ms,
            gpu_timestamps: stamps,
            wall_ms: gpu_ms,
            rays: 0,
            nonfinite: 0,
            variance: None,
            guided: kernels.iter().any(|&g| g),
            tiles,
        }
    }

    /// Each frame's kernels over `frames` frames of `tiles` tiles, the guided kernel at
    /// `guided(frames it has sampled in)`.
    fn run(
        frames: usize,
        tiles: usize,
        stamps: bool,
        guided: impl Fn(usize) -> (f64, f64),
    ) -> Vec<Vec<bool>> {
        let mut c = KernelChoice::new();
        let mut trained = 0;
        (0..frames)
            .map(|i| {
                let kernels = c.next(tiles);
                let f = frame(&kernels, i == 0, guided(trained), stamps);
                trained += f.guided as usize;
                c.record(&f, 0.0);
                kernels
            })
            .collect()
    }

    fn whole_guided(kernels: &[Vec<bool>]) -> usize {
        kernels.iter().filter(|k| k.iter().all(|&g| g)).count()
    }

    /// The guided kernel's work in whole frames: its share of each frame's tiles, summed.
    fn guided_work(kernels: &[Vec<bool>]) -> f64 {
        kernels.iter().map(|k| k.iter().filter(|&&g| g).count() as f64 / k.len() as f64).sum()
    }

    /// Frames in which some tile sampled the guide.
    fn explored(kernels: &[Vec<bool>]) -> usize {
        kernels.iter().filter(|k| k.iter().any(|&g| g)).count()
    }

    /// Under water the guide wins: all frames but two probes sample it, and the probes run
    /// the unguided kernel on about one tile in seven, on different tiles.
    #[test]
    fn a_guide_that_pays_runs_everywhere_but_two_probes() {
        let kernels = run(30, 16, true, |_| (0.3, 1.25));
        assert_eq!(whole_guided(&kernels), 28, "{kernels:?}");
        let probes: Vec<&Vec<bool>> = kernels.iter().filter(|k| k.iter().any(|&g| !g)).collect();
        assert_eq!(probes.len(), 2);
        for p in &probes {
            let off = p.iter().filter(|&&g| !g).count();
            assert!((2..=3).contains(&off), "{off} of 16 tiles probed");
        }
        assert_ne!(probes[0], probes[1], "both probes on the same tiles");
    }

    /// Variance 1 at 1.27 times the time (cornell-wall on lavapipe): after the first frame
    /// and the two probes the guide runs only in probes of its own, on one tile in seven, in
    /// ceil(sqrt(k)) of k frames; the rest run unguided. Its work is then the first frame,
    /// the probe frames' other tiles and a seventh of a frame per probe of its own.
    #[test]
    fn a_guide_that_does_not_pay_fades_to_sqrt_k_probes() {
        for frames in [30, 100, 1000] {
            let kernels = run(frames, 16, true, |_| (1.0, 1.27));
            assert_eq!(whole_guided(&kernels), 1, "{frames} frames: {kernels:?}");
            let bound = (frames as f64).sqrt().ceil() as usize;
            let probed = explored(&kernels);
            assert!(probed.abs_diff(bound) <= 1, "{frames} frames: {probed} explored, bound {bound}");
            // One tile in seven of 16 is 2 or 3 tiles.
            for k in &kernels[1..3] {
                assert!((13..=14).contains(&k.iter().filter(|&&g| g).count()), "{frames} frames: {k:?}");
            }
            for k in kernels.iter().skip(3).filter(|k| k.iter().any(|&g| g)) {
                let n = k.iter().filter(|&&g| g).count();
                assert!((2..=3).contains(&n), "{frames} frames: a probe of the guide {k:?}");
            }
            let own_probes = (probed - 3) as f64;
            let work = guided_work(&kernels);
            assert!(
                work <= 1.0 + 2.0 * 14.0 / 16.0 + own_probes * 3.0 / 16.0,
                "{frames} frames: work {work}"
            );
        }
    }

    /// The guide's probes go round the tiles: every tile is probed again in a long render, so
    /// no part of the image keeps only the guide's first estimate.
    #[test]
    fn the_guides_probes_visit_every_tile() {
        let kernels = run(400, 16, true, |_| (1.0, 1.27));
        for t in 0..16 {
            let probes = kernels.iter().skip(3).filter(|k| k[t] && k.iter().any(|&g| !g)).count();
            assert!(probes >= 2, "tile {t}: {probes} probes of the guide");
        }
    }

    /// The first frame of the unguided kernel takes 50 times as long (the driver compiling
    /// its pipeline): its time is left out, so a guide that does not pay still loses.
    #[test]
    fn a_kernels_first_frame_is_not_timed() {
        let mut c = KernelChoice::new();
        let mut unguided_seen = false;
        let mut kernels = Vec::new();
        for i in 0..30 {
            let k = c.next(16);
            let mut f = frame(&k, i == 0, (1.0, 1.27), true);
            if !unguided_seen && k.iter().any(|&g| !g) {
                for t in f.tiles.iter_mut().filter(|t| !t.guided) {
                    t.ms = Some(50.0);
                }
                unguided_seen = true;
            }
            c.record(&f, 0.0);
            kernels.push(k);
        }
        assert!(guided_work(&kernels) < 4.0, "{kernels:?}");
    }

    /// A probe that falls in a slow spell of the machine (every tile of its frame 1.5 times
    /// slower, the guided ones too) does not make the unguided kernel look dear: a guide that
    /// does not pay still loses.
    #[test]
    fn a_slow_probe_frame_does_not_decide() {
        for slow_probe in [0, 1] {
            let mut c = KernelChoice::new();
            let (mut kernels, mut probes) = (Vec::new(), 0);
            for i in 0..30 {
                let k = c.next(16);
                let mut f = frame(&k, i == 0, (1.0, 1.15), true);
                let probe = k.iter().any(|&g| !g) && k.iter().any(|&g| g);
                if probe {
                    if probes == slow_probe || probes == 1 {
                        for t in f.tiles.iter_mut() {
                            t.ms = t.ms.map(|ms| 1.5 * ms);
                        }
                    }
                    probes += 1;
                }
                c.record(&f, 0.0);
                kernels.push(k);
            }
            assert!(guided_work(&kernels) < 4.0, "slow probe {slow_probe}: {kernels:?}");
        }
    }

    /// One guided frame with a firefly (its estimate 40 times the others') does not hand the
    /// render to the unguided kernel.
    #[test]
    fn one_firefly_frame_does_not_decide() {
        let mut c = KernelChoice::new();
        let mut kernels = Vec::new();
        for i in 0..30 {
            let k = c.next(16);
            let v = if i == 12 { 12.0 } else { 0.3 };
            c.record(&frame(&k, i == 0, (v, 1.25), true), 0.0);
            kernels.push(k);
        }
        assert_eq!(whole_guided(&kernels), 28, "{kernels:?}");
    }

    /// A firefly in one guided tile of a probe frame (that tile's estimate 40 times the
    /// others'), before the first comparison, does not hand the render to the unguided kernel.
    #[test]
    fn one_firefly_tile_in_a_probe_frame_does_not_decide() {
        // Frame 2 probes tiles 1, 8 and 15 (the guide runs on them in frame 3), frame 3 tiles 2
        // and 9 (the guide ran on them in frame 2): the five tiles of the first comparison.
        for (frame_with_firefly, tile) in [(1, 2), (1, 9), (2, 1), (2, 8), (2, 15)] {
            let mut c = KernelChoice::new();
            let mut kernels = Vec::new();
            for i in 0..30 {
                let k = c.next(16);
                let mut f = frame(&k, i == 0, (0.3, 1.25), true);
                if i == frame_with_firefly && f.tiles[tile].guided {
                    let t = &mut f.tiles[tile];
                    t.variance_sum *= 40.0;
                }
                c.record(&f, 0.0);
                kernels.push(k);
            }
            assert!(
                whole_guided(&kernels) >= 26,
                "firefly in frame {frame_with_firefly}, tile {tile}: {kernels:?}"
            );
        }
    }

    /// A multiplier between exp(-0.4) and exp(0.4), fixed per tile and frame: the spread of
    /// per-tile estimates between tiles and frames.
    fn tile_noise(tile: usize, frame: usize) -> f64 {
        let mut h = (tile as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (frame as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
        h ^= h >> 29;
        h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h ^= h >> 32;
        (0.4 * (2.0 * (h % 1_000_003) as f64 / 1_000_003.0 - 1.0)).exp()
    }

    /// 30 frames of 16 tiles, each tile's variance times [`tile_noise`], the unguided kernel's
    /// `first_probes` times higher in its first two frames (the probes before the first
    /// comparison).
    fn run_noisy(guided: (f64, f64), first_probes: f64) -> Vec<Vec<bool>> {
        let mut c = KernelChoice::new();
        let (mut kernels, mut unguided_frames) = (Vec::new(), 0);
        for i in 0..30 {
            let k = c.next(16);
            let mut f = frame(&k, i == 0, guided, true);
            let unlucky = unguided_frames < 2;
            for (t, tile) in f.tiles.iter_mut().enumerate() {
                let scale = if !tile.guided && unlucky { first_probes } else { 1.0 };
                tile.variance_sum *= scale * tile_noise(t, i);
            }
            unguided_frames += k.iter().any(|&g| !g) as usize;
            c.record(&f, 0.0);
            kernels.push(k);
        }
        kernels
    }

    /// The guide at the unguided kernel's variance and 1.25 times its time (cornell-wall),
    /// with the unguided probes before the first comparison reading 1.5 times their
    /// variance: the guide appears to win, but within the tiles' spread, so the unguided
    /// kernel probes on other tiles, which read true, and takes the render. Without the
    /// further probes nothing refreshed the unguided estimate and the guide ran all 30 frames.
    #[test]
    fn a_close_comparison_probes_the_unguided_kernel_again() {
        let kernels = run_noisy((1.0, 1.25), 1.5);
        assert!(guided_work(&kernels) < 8.0, "guided work {}: {kernels:?}", guided_work(&kernels));
    }

    /// With the same spread between tiles, a guide that clearly pays (under water) is not
    /// probed again: all frames but the two probes sample it everywhere.
    #[test]
    fn a_clear_win_probes_no_more() {
        for first_probes in [1.0, 1.5] {
            let kernels = run_noisy((0.3, 1.25), first_probes);
            assert_eq!(whole_guided(&kernels), 28, "{kernels:?}");
        }
    }

    /// The comparison is variance times time.
    #[test]
    fn the_choice_weighs_variance_by_time() {
        let guided = |v: f64, ms: f64| whole_guided(&run(40, 16, true, |_| (v, ms)));
        assert!(guided(0.8, 1.3) < 2, "0.8 x 1.3 = 1.04 > 1 should lose");
        assert!(guided(0.7, 1.3) > 35, "0.7 x 1.3 = 0.91 < 1 should win");
    }

    /// A guide that learns to pay takes over: its estimate comes from its latest frames.
    #[test]
    fn a_guide_that_learns_takes_over() {
        let kernels = run(60, 16, true, |n| (2.0 / (1.0 + n as f64), 1.2));
        assert!(kernels[45..].iter().all(|k| k.iter().all(|&g| g)), "{kernels:?}");
    }

    /// A guide that loses at first and pays once it has trained in 6 frames: the frames of
    /// its probes, the 7th of which is frame 37. Its probes' tiles show it, and it takes over
    /// within a few probes (in frame 51), not once every tile has been probed again.
    #[test]
    fn a_guide_that_learns_in_its_probes_takes_over() {
        let kernels = run(120, 16, true, |n| if n < 6 { (1.5, 1.2) } else { (0.3, 1.2) });
        let back = kernels.iter().skip(3).position(|k| k.iter().all(|&g| g)).map(|i| i + 4);
        assert!(back.is_some_and(|b| (37..=60).contains(&b)), "taken over in frame {back:?}: {kernels:?}");
        assert!(kernels[back.unwrap() + 1..].iter().all(|k| k.iter().all(|&g| g)), "{kernels:?}");
    }

    /// With fewer tiles than the stride, each probe still runs the unguided kernel somewhere,
    /// on other tiles each time.
    #[test]
    fn few_tiles_still_probe_twice() {
        for tiles in [2, 3, 4, 9] {
            let kernels = run(30, tiles, true, |_| (0.3, 1.25));
            let probes: Vec<&Vec<bool>> = kernels.iter().filter(|k| k.iter().any(|&g| !g)).collect();
            assert_eq!(probes.len(), 2, "{tiles} tiles: {kernels:?}");
            assert!(
                probes.iter().all(|p| p.iter().any(|&g| g)),
                "{tiles} tiles: a probe took the whole frame"
            );
            assert_ne!(probes[0], probes[1], "{tiles} tiles");
        }
    }

    /// Without a time per tile, or with one tile, a probe is a whole unguided frame: a guide
    /// that pays runs in every frame but the two probes (the second one timed), and one that
    /// does not pay still loses.
    #[test]
    fn without_tile_times_the_probe_is_a_whole_frame() {
        for (tiles, stamps) in [(16, false), (1, true)] {
            let kernels = run(30, tiles, stamps, |_| (0.3, 1.25));
            assert_eq!(kernels[1], vec![false; tiles], "{tiles} tiles, stamps {stamps}");
            assert_eq!(kernels[3], vec![false; tiles], "{tiles} tiles, stamps {stamps}");
            assert_eq!(whole_guided(&kernels), 28, "{tiles} tiles, stamps {stamps}: {kernels:?}");
            // Its own probes are whole frames too: ceil(sqrt(k)) of k.
            let losing = run(30, tiles, stamps, |_| (1.0, 1.27));
            assert!(whole_guided(&losing) <= 7, "{tiles} tiles, stamps {stamps}: {losing:?}");
            assert_eq!(
                whole_guided(&losing),
                explored(&losing),
                "{tiles} tiles, stamps {stamps}: {losing:?}"
            );
        }
    }
}
