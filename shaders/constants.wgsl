// Shared numeric constants. Rust twins: `gpu::sampling::{PI, INV_PI, ...}`
// (f32 values, written with enough digits to round to the nearest f32).

const PI: f32 = 3.14159265358979323846;
const TWO_PI: f32 = 6.28318530717958647693;
const FOUR_PI: f32 = 12.5663706143591729539;
const INV_PI: f32 = 0.318309886183790671538;
const INV_TWO_PI: f32 = 0.159154943091895335769;
const INV_FOUR_PI: f32 = 0.0795774715459476678844;
const PI_OVER_2: f32 = 1.57079632679489661923;
const PI_OVER_4: f32 = 0.785398163397448309616;

// Largest finite f32: "no hit yet" distance.
const F32_MAX: f32 = 3.40282347e38;
// 2^-24: one unit of the 24-bit uniform random numbers from rng.wgsl.
const INV_2_POW_24: f32 = 5.9604644775390625e-8;
