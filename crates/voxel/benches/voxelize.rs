//! Voxelizer throughput at the poster's grid sizes: `cargo bench -p voxel`.
use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use scene::Aabb;
use voxel::{VoxelGrid, voxelize};

/// `n` triangles of about `size` (relative to the unit box) at random places and orientations.
fn soup(n: usize, size: f32, seed: u64) -> Vec<([Vec3; 3], bool)> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut r = move || Vec3::new(rng.random(), rng.random(), rng.random());
    (0..n)
        .map(|i| {
            let c = r();
            ([c, c + size * (r() - 0.5), c + size * (r() - 0.5)], i % 50 == 0)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let unit = Aabb::new(Vec3::ZERO, Vec3::ONE);
    let g11 = VoxelGrid::padded(unit, [11, 11, 11]).unwrap();
    let g13 = VoxelGrid::padded(unit, [13, 18, 13]).unwrap();
    let fine = soup(100_000, 0.02, 1);
    let medium = soup(5_000, 0.2, 2);
    let huge = soup(1_000, 2.0, 3);
    c.bench_function("100k small triangles, 11^3", |b| b.iter(|| voxelize(&g11, fine.iter().copied())));
    c.bench_function("5k medium triangles, 13x18x13", |b| b.iter(|| voxelize(&g13, medium.iter().copied())));
    c.bench_function("1k grid-spanning triangles, 13x18x13", |b| {
        b.iter(|| voxelize(&g13, huge.iter().copied()))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
