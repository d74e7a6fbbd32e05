//! Shared helpers of the record tests that need the GPU or `gpu::stats` (moved here from
//! crates/record/tests so that record has no dev-dependency above it): the fine direction
//! cells of the guide chi-square tests, and the test cases. The GPU context and the
//! chi-square helpers are `gpu::testing`'s.

#![allow(dead_code)]

use std::f64::consts::TAU;

use glam::Vec3;
use gpu::sampling::Rng;
use record::measure::{SphereQuadrature, synthetic_fields};
use record::{Curve, Guide, IrradianceRecord, quantize_bins};

/// Fine cells: 64 azimuth x 32 polar, uniform in phi and cos(theta) (so
/// equal solid angle, 4 x 4 per record bin).
pub const CELL_PHI: usize = 64;
pub const CELL_COS: usize = 32;
pub const CELLS: usize = CELL_PHI * CELL_COS;

/// Fine cell of a world direction, in f64 (acos / atan2 are fine on the CPU side), in the
/// record frame (pole +y' = world +Z).
pub fn cell_of(d: Vec3) -> usize {
    let d = record::bins::to_record_frame(d).as_dvec3();
    let c = d.y / d.length();
    let row = (((1.0 - c) * CELL_COS as f64 / 2.0) as usize).min(CELL_COS - 1);
    let mut phi = d.z.atan2(d.x);
    if phi < 0.0 {
        phi += TAU;
    }
    let col = ((phi / TAU * CELL_PHI as f64) as usize).min(CELL_PHI - 1);
    row * CELL_PHI + col
}

/// The record bin that holds fine cell `cell`.
pub fn bin_of_cell(cell: usize) -> u32 {
    let (row, col) = (cell / CELL_PHI, cell % CELL_PHI);
    ((row / 4) * 16 + col / 4) as u32
}

/// Expected counts of `n` guide samples per fine cell: the pdf is constant
/// over each bin, so a cell gets exactly `n * P(bin) / 16`.
pub fn expected_cells(guide: &Guide, n: u64) -> Vec<f64> {
    (0..CELLS).map(|c| n as f64 * guide.bin_probability(bin_of_cell(c)) as f64 / 16.0).collect()
}

/// Counts directions per fine cell.
pub fn count_cells(dirs: impl Iterator<Item = Vec3>) -> Vec<u64> {
    let mut counts = vec![0u64; CELLS];
    for d in dirs {
        counts[cell_of(d)] += 1;
    }
    counts
}

/// The named records the sampler tests run on.
pub fn test_records() -> Vec<(&'static str, IrradianceRecord)> {
    let q = SphereQuadrature::fibonacci(1 << 16);
    let fields = synthetic_fields();
    let (_, lamp) = &fields[6];
    let peaked = quantize_bins(&q.bin_means(&q.eval(lamp)), Curve::Log);
    let mut single = IrradianceRecord::EMPTY;
    single.set(37, 9);
    let mut one_saturated = IrradianceRecord::filled(1);
    one_saturated.set(70, 15);
    let mut rng = Rng::new(1, 2, 3);
    let mut random = IrradianceRecord::EMPTY;
    for b in 0..128 {
        random.set(b, (rng.next_u32() % 16) as u8);
    }
    vec![
        ("uniform", IrradianceRecord::filled(7)),
        ("peaked", peaked),
        ("single bin", single),
        ("saturated", IrradianceRecord::filled(15)),
        ("one saturated bin", one_saturated),
        ("random", random),
        ("empty", IrradianceRecord::EMPTY),
    ]
}

/// The shading normals of the sampler tests: the axes and one that cuts bins
/// at the horizon.
pub fn test_normals() -> Vec<(&'static str, Vec3)> {
    vec![
        ("+x", Vec3::X),
        ("-x", -Vec3::X),
        ("+y", Vec3::Y),
        ("-y", -Vec3::Y),
        ("+z", Vec3::Z),
        ("-z", -Vec3::Z),
        ("oblique", Vec3::new(1.0, 0.3, -0.7).normalize()),
    ]
}

#[allow(unused_imports)]
pub use record::bins::{edge_distance, uniform_sphere as uniform_dir};
