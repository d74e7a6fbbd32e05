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
// A path would need 2^34 numbers to wrap the counter.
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
