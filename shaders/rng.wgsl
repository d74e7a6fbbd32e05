// Deterministic per-invocation random numbers.
//
// `pcg_hash` is the 32-bit PCG hash of Jarzynski & Olano 2020 ("Hash Functions
// for GPU Rendering", JCGT 9(3)): one LCG step followed by the RXS-M-XS output
// permutation. It is a bijection on u32, so distinct inputs never collide.
// The stream is a PCG-RXS-M-XS-32 generator: the state advances by the same
// LCG step and each output is the permuted new state, i.e.
// `rand_u32() == pcg_hash(previous state)`.
//
// Seeding from (pixel index, frame, seed) nests the hash, so for a fixed
// (frame, seed) every pixel gets a distinct starting state (and likewise for
// frames at a fixed pixel): results do not depend on dispatch order.
//
// The state is a module-scope `var<private>`: one stream per invocation,
// started with `rng_init`. Rust twin: `gpu::sampling::{pcg_hash, Rng}`.

#import constants

var<private> rng_state: u32;

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn rng_seed(pixel: u32, frame: u32, seed: u32) -> u32 {
    return pcg_hash(pixel ^ pcg_hash(frame ^ pcg_hash(seed)));
}

fn rng_init(pixel: u32, frame: u32, seed: u32) {
    rng_state = rng_seed(pixel, frame, seed);
}

fn rand_u32() -> u32 {
    let old = rng_state;
    rng_state = old * 747796405u + 2891336453u;
    return pcg_hash(old);
}

// Uniform in [0, 1): the top 24 bits, so every value is exact in f32 and 1.0
// is never returned.
fn rand_f32() -> f32 {
    return f32(rand_u32() >> 8u) * INV_2_POW_24;
}

fn rand_2f() -> vec2f {
    let x = rand_f32();
    let y = rand_f32();
    return vec2f(x, y);
}
