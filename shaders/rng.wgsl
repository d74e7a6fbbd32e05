// Counter-based random numbers: every number is a pure function of
// (pixel, frame, seed, counter), so streams of different pixels, frames
// (sample indices) and seeds can never overlap, whatever the image size or spp.
//
// `pcg4d` is the 4D PCG hash of Jarzynski & Olano 2020 ("Hash Functions for GPU
// Rendering", JCGT 9(3)), which passes BigCrush on grid-structured inputs. Each
// of its steps is invertible (a per-lane LCG, adds of products of the other
// lanes, a xorshift), so it is a bijection on 128 bits: distinct keys
// (pixel, frame, seed, block) give distinct 128-bit blocks. One block yields
// four numbers; `rng_counter` counts the numbers drawn, block = counter / 4.
// A path would need 2^32 numbers to wrap the counter.
//
// The generator is a module-scope `var<private>` triple: one stream per
// invocation, started with `rng_init`. Rust twin: `gpu::sampling::{pcg4d, Rng}`.

#import constants

var<private> rng_key: vec3u;
var<private> rng_counter: u32;
var<private> rng_block: vec4u;

fn pcg4d(key: vec4u) -> vec4u {
    var v = key * 1664525u + 1013904223u;
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    v ^= v >> vec4u(16u);
    v.x += v.y * v.w;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v.w += v.y * v.z;
    return v;
}

fn rng_init(pixel: u32, frame: u32, seed: u32) {
    rng_key = vec3u(pixel, frame, seed);
    rng_counter = 0u;
}

fn rand_u32() -> u32 {
    let lane = rng_counter & 3u;
    if (lane == 0u) {
        rng_block = pcg4d(vec4u(rng_key, rng_counter >> 2u));
    }
    rng_counter += 1u;
    return rng_block[lane];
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

// The stratified pixel sampler: where in its pixel frame `frame`'s camera ray goes. A pixel
// has two streams of points, its even and its odd frames; point n of a stream is point n of
// the Sobol (0, 2)-sequence (van der Corput's radical inverse and Sobol's second dimension),
// each coordinate Owen-scrambled by a random seed of the pixel and stream (the hash-based
// nested uniform scramble of Burley 2020, "Practical Hash-based Owen Scrambling", JCGT 9(4)).
// - Each point is uniform in the pixel: a uniform seed added to any value is uniform, and the
//   scramble's other steps are bijections. So each frame is unbiased.
// - A scramble keeps the (0, 2)-sequence's strata: every 2^k consecutive points from a
//   multiple of 2^k put one point in each elementary box of area 2^-k. So the part of a
//   pixel's variance that is its own footprint (an emitter's silhouette, an edge) falls much
//   faster than 1 / frames: over 16 points of a stream an edge's squared error is about 0.17
//   of independent points', and 0.34 with the R2 sequence tried first
//   (`crates/gpu/tests/pixel_sampler.rs`).
// - The two streams are independent of each other, so a frame of one can be compared with the
//   other's mean without the strata's correlation: pathtrace.wgsl's per-frame variance
//   estimate (`finish_path`) does that.
// The seeds' key can never be one of the rng's: its block index is above any counter / 4.
// Rust twin: `gpu::sampling::pixel_jitter`.
const PIXEL_SEED_BLOCK: u32 = 0x9e3779b9u;

// Sobol's second dimension of point n: the generator matrix is Pascal's triangle mod 2, whose
// column k is v_k = v_{k-1} ^ (v_{k-1} >> 1) from v_0 = 2^31.
fn sobol_second(n: u32) -> u32 {
    var v = 0x80000000u;
    var x = 0u;
    for (var i = n; i != 0u; i >>= 1u) {
        if ((i & 1u) != 0u) {
            x ^= v;
        }
        v ^= v >> 1u;
    }
    return x;
}

// Burley's scramble: the Laine-Karras permutation on the bit-reversed value, in which bit k
// of the result depends only on bits <= k (adds and multiplies carry upwards only), so the
// original value's high bits decide its low bits' flips: a nested uniform scramble.
fn owen_scramble(x: u32, seed: u32) -> u32 {
    var v = reverseBits(x);
    v += seed;
    v ^= v * 0x6c50b47cu;
    v ^= v * 0xb82f1e52u;
    v ^= v * 0xc7afe638u;
    v ^= v * 0x8d22f6e6u;
    return reverseBits(v);
}

fn pixel_jitter(pixel: u32, frame: u32, seed: u32) -> vec2f {
    let stream = frame & 1u;
    let seeds = pcg4d(vec4u(pixel, 0xffffffffu - stream, seed, PIXEL_SEED_BLOCK)).xy;
    let n = frame >> 1u;
    let p = vec2u(owen_scramble(reverseBits(n), seeds.x), owen_scramble(sobol_second(n), seeds.y));
    return vec2f(p >> vec2u(8u)) * INV_2_POW_24;
}
