//! Frame by frame, whether a learning renderer samples its guide or runs the unguided kernel.
//!
//! # Why
//!
//! The guide costs time in every frame it is used, even where it removes no variance: on
//! lavapipe a divergent branch runs masked whatever its lanes decide, so the learning kernel
//! with alpha 0 in every voxel still took 1.16-1.19 unguided frames (cornell-wall, 1024²).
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
//! - The first frame samples the guide (its prior starts learning at once), the next frame
//!   that can be measured runs unguided, then the guide again: both kernels get an estimate.
//!   (The accumulation's first frame has no estimate: no earlier mean.)
//! - The guided kernel runs in at least `ceil(sqrt(k))` of the first `k` frames. It is the
//!   only one that learns, so its estimate goes stale and it needs samples to improve; the
//!   share `sqrt(k) / k` goes to 0, so in a long render a guide that does not pay costs
//!   nothing in the limit. The unguided kernel does not change, and is run again only when
//!   it wins: more exploration of it would cost a scene where guiding pays (one unguided
//!   frame among 30 under water costs about 7 % of variance).
//! - Otherwise the kernel with the lower `variance x time` runs: the guided one's from the
//!   latest half of its frames (it improves as it learns), the unguided one's from all.
//!
//! No constant of the rule is a scene's: it compares what the two kernels measure.

/// One frame as the choice saw it.
#[derive(Clone, Copy, Debug)]
struct Frame {
    guided: bool,
    variance: Option<f64>,
    ms: f64,
}

/// The record of frames so far, and the choice for the next one.
#[derive(Clone, Debug, Default)]
pub struct KernelChoice {
    frames: Vec<Frame>,
}

impl KernelChoice {
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the frame just rendered: which kernel ran, its variance estimate and its cost
    /// (the frame and, after a guided one, the learner's update; not the guide's build).
    pub fn record(&mut self, guided: bool, variance: Option<f64>, ms: f64) {
        self.frames.push(Frame { guided, variance, ms });
    }

    /// Whether the next frame samples the guide.
    pub fn guide_next(&self) -> bool {
        let k = self.frames.len() + 1;
        let (guided, unguided) = (self.of(true), self.of(false));
        let measured = |f: &[Frame]| f.iter().filter(|f| f.variance.is_some()).count();
        if guided.is_empty() {
            return true;
        }
        if measured(&unguided) == 0 {
            return false;
        }
        if measured(&guided) == 0 || guided.len() < (k as f64).sqrt().ceil() as usize {
            return true;
        }
        let newest = &guided[guided.len() / 2..];
        match (cost(newest), cost(&unguided)) {
            (Some(g), Some(u)) => g <= u,
            _ => true,
        }
    }

    /// How many frames each kernel ran: (guided, unguided).
    pub fn counts(&self) -> (usize, usize) {
        (self.of(true).len(), self.of(false).len())
    }

    fn of(&self, guided: bool) -> Vec<Frame> {
        self.frames.iter().copied().filter(|f| f.guided == guided).collect()
    }
}

/// Mean variance times mean time over the frames that carry an estimate; `None` if none does.
fn cost(frames: &[Frame]) -> Option<f64> {
    let measured: Vec<&Frame> = frames.iter().filter(|f| f.variance.is_some()).collect();
    if measured.is_empty() {
        return None;
    }
    let n = measured.len() as f64;
    let variance = measured.iter().map(|f| f.variance.unwrap_or(0.0)).sum::<f64>() / n;
    let ms = measured.iter().map(|f| f.ms).sum::<f64>() / n;
    Some(variance * ms)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `frames` frames where the guided kernel has `variance` and `ms` and the unguided
    /// one 1 and 1 (the accumulation's first frame unestimated): the kernel of each frame.
    fn run(frames: usize, guided: (f64, f64)) -> Vec<bool> {
        let mut c = KernelChoice::new();
        (0..frames)
            .map(|i| {
                let g = c.guide_next();
                let (v, ms) = if g { guided } else { (1.0, 1.0) };
                c.record(g, (i > 0).then_some(v), ms);
                g
            })
            .collect()
    }

    #[test]
    fn a_guide_that_pays_runs_every_frame_but_one() {
        let kernels = run(30, (0.3, 1.25));
        assert_eq!(&kernels[..3], &[true, false, true]);
        assert!(kernels[3..].iter().all(|&g| g), "{kernels:?}");
    }

    /// Guided: variance 1, 1.27 times the time (cornell-wall on lavapipe): it runs in
    /// ceil(sqrt(k)) of k frames, no more.
    #[test]
    fn a_guide_that_does_not_pay_fades_to_sqrt_k_frames() {
        for frames in [30, 100, 1000] {
            let kernels = run(frames, (1.0, 1.27));
            let guided = kernels.iter().filter(|&&g| g).count();
            let bound = (frames as f64).sqrt().ceil() as usize;
            assert!(guided <= bound + 1 && guided >= bound - 1, "{frames} frames: {guided} guided");
            assert!(!kernels[1], "the second frame measures the unguided kernel");
        }
    }

    /// The comparison is variance times time: lower variance that costs more time than it
    /// saves loses, and a slower kernel that saves more variance than it costs wins.
    #[test]
    fn the_choice_weighs_variance_by_time() {
        let guided = |v: f64, ms: f64| run(40, (v, ms)).iter().filter(|&&g| g).count();
        assert!(guided(0.8, 1.3) < 10, "0.8 x 1.3 = 1.04 > 1 should lose");
        assert!(guided(0.7, 1.3) > 35, "0.7 x 1.3 = 0.91 < 1 should win");
    }

    /// A guide that learns to pay takes over: its estimate comes from its latest frames.
    #[test]
    fn a_guide_that_learns_takes_over() {
        let mut c = KernelChoice::new();
        let mut kernels = Vec::new();
        let mut guided_frames = 0;
        for i in 0..60 {
            let g = c.guide_next();
            // The guide's variance falls with its training frames: 2.0, 1.0, 0.67, 0.5, ...
            let (v, ms) = if g { (2.0 / (1.0 + guided_frames as f64), 1.2) } else { (1.0, 1.0) };
            guided_frames += g as usize;
            c.record(g, (i > 0).then_some(v), ms);
            kernels.push(g);
        }
        assert!(kernels[45..].iter().all(|&g| g), "{kernels:?}");
        assert!(c.counts().1 >= 1);
    }
}
