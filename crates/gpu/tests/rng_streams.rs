//! The path tracer's random streams (`rng.wgsl`, twin `gpu::sampling::Rng`, bit-exact on the GPU
//! by `gpu_sampling.rs`) are independent across (pixel, frame, seed) keys: no two streams share a
//! run of numbers, and numbers of neighbouring keys are uncorrelated. Both tests carry a negative
//! control, the single-cycle generator this one replaced, so a test that cannot fail shows up.

use gpu::sampling::Rng;
use gpu::stats::{chi_square, sidak};

/// The generator `rng.wgsl` had before: one 32-bit PCG state per path, seeded by nested
/// hashes. All its streams are windows of one 2^32 cycle.
struct SingleCycle(u32);

impl SingleCycle {
    fn new(pixel: u32, frame: u32, seed: u32) -> Self {
        Self(hash(pixel ^ hash(frame ^ hash(seed))))
    }
    fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
        hash(old)
    }
}

fn hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Every pair of consecutive numbers of `keys` streams of `len` numbers, as u64s, sorted; returns
/// how many are repeated. Independent streams repeat a 64-bit pair with probability about
/// `n^2 / 2^65` (1e-5 for the sizes below), so any repeat means two streams share a run.
fn repeated_pairs(mut stream: impl FnMut(u32) -> Box<dyn FnMut() -> u32>, keys: u32, len: usize) -> usize {
    let mut pairs = Vec::with_capacity(keys as usize * (len - 1));
    for k in 0..keys {
        let mut next = stream(k);
        let mut prev = next();
        for _ in 1..len {
            let x = next();
            pairs.push(((prev as u64) << 32) | x as u64);
            prev = x;
        }
    }
    pairs.sort_unstable();
    pairs.windows(2).filter(|w| w[0] == w[1]).count()
}

/// 8192 pixels x 2 frames of 512 numbers each (8.4 M pairs). A 512-spp 1024 x 1024 reference
/// draws about 10^10 numbers, so the single cycle is visibly shared already at this size: about
/// `keys^2 * len / 2^32` = 32 overlapping stream pairs are expected from it.
#[test]
fn no_two_streams_share_a_run() {
    const PIXELS: u32 = 8192;
    let key = |k: u32| (k % PIXELS, k / PIXELS, 7u32);
    let counter = |k| {
        let (p, f, s) = key(k);
        let mut r = Rng::new(p, f, s);
        Box::new(move || r.next_u32()) as Box<dyn FnMut() -> u32>
    };
    assert_eq!(repeated_pairs(counter, 2 * PIXELS, 512), 0, "counter-based streams share a run");

    let single = |k| {
        let (p, f, s) = key(k);
        let mut r = SingleCycle::new(p, f, s);
        Box::new(move || r.next_u32()) as Box<dyn FnMut() -> u32>
    };
    assert!(repeated_pairs(single, 2 * PIXELS, 512) > 0, "negative control: the single cycle should overlap");
}

/// Numbers `j` of the streams at key `k` and at a neighbouring key (next pixel, next row of a
/// 1024-wide image, next frame, next seed) binned as pairs into 16 x 16 cells: Pearson's
/// chi-square against independence, family-wise level 0.01 (Šidák) over the neighbours and
/// dimensions. With 65,536 pairs per test it rejects a correlation coefficient of about 0.02
/// with high power.
#[test]
fn neighbouring_keys_are_uncorrelated() {
    const KEYS: u32 = 1 << 16;
    const DIMS: usize = 6;
    let neighbours: [(&str, [u32; 3]); 4] =
        [("pixel", [1, 0, 0]), ("row", [1024, 0, 0]), ("frame", [0, 1, 0]), ("seed", [0, 0, 1])];
    let level = sidak(0.01, neighbours.len() * DIMS);
    let draw = |p: u32, f: u32, s: u32| {
        let mut r = Rng::new(p, f, s);
        [(); DIMS].map(|_| r.next_u32())
    };
    for (name, [dp, df, ds]) in neighbours {
        let mut cells = vec![[0u64; 256]; DIMS];
        for k in 0..KEYS {
            let (p, f, s) = (k * 3 % 1_048_576, k / 4096, 11 + k % 5);
            let (a, b) = (draw(p, f, s), draw(p + dp, f + df, s + ds));
            for j in 0..DIMS {
                cells[j][((a[j] >> 28) * 16 + (b[j] >> 28)) as usize] += 1;
            }
        }
        for (j, c) in cells.iter().enumerate() {
            let t = chi_square(c, &[KEYS as f64 / 256.0; 256]);
            assert!(t.p_value >= level, "{name} neighbour, number {j}: {t:?} (level {level:.2e})");
        }
    }
}

/// Negative control for the pair test: a neighbour whose numbers are the key's own plus a little
/// noise (as two overlapping streams would be, less exactly) is rejected.
#[test]
fn pair_test_rejects_a_near_copy() {
    let mut cells = [0u64; 256];
    let mut r = Rng::new(1, 2, 3);
    let xs: Vec<u32> = (0..65_537).map(|_| r.next_u32()).collect();
    for w in xs.windows(2) {
        cells[((w[0] >> 28) * 16 + (w[0].wrapping_add(w[1] >> 3) >> 28)) as usize] += 1;
    }
    assert!(chi_square(&cells, &[65_536.0 / 256.0; 256]).p_value < 1e-6);
}
