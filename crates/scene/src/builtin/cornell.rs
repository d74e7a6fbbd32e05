//! A Cornell box split by a thin centre wall: the emitter is over the right half, so the left
//! half is lit only indirectly, through the opening the wall leaves at the front. Poster: 5,306
//! triangles, 13 x 18 x 13 voxels.

use super::mesh::MeshData;
use crate::types::{Camera, Settings};
use crate::write::{GltfBuilder, MaterialDesc};
use glam::{Mat3, Vec3};

/// Wall tessellation: 7 quads x 578 + sphere 1,224 + the rest gives 5,292 triangles.
const WALL_N: u32 = 17;

pub fn cornell_wall() -> GltfBuilder {
    let (mut b, white) = partitioned_box(WALL_N);
    // A tall block in the dark left half, a sphere in the lit right half.
    let block = MeshData::cuboid(Vec3::new(-0.25, 0.0, -0.25), Vec3::new(0.25, 1.1, 0.25), 1)
        .transformed(Mat3::from_rotation_y(0.35), Vec3::new(-0.5, 0.0, -0.35));
    b.mesh("block", &block.positions, Some(&block.normals), &block.indices, white);
    let sphere = MeshData::sphere(Vec3::new(0.5, 0.35, 0.25), 0.35, 36, 18);
    b.mesh("sphere", &sphere.positions, Some(&sphere.normals), &sphere.indices, white);

    b.camera("camera", &camera(), 1.0);
    b.settings(&Settings { voxel_dims: [13, 18, 13], max_depth: 66, reference_spp: 4096 });
    b
}

/// The speed benchmark's scene (`cargo xtask speed`): the same box, partition and emitter with
/// one quad per face and nothing else, 24 triangles, so that a renderer's time goes to its
/// paths rather than to its traversal of a big mesh.
pub fn cornell_box() -> GltfBuilder {
    let (mut b, _) = partitioned_box(1);
    b.camera("camera", &camera(), 1.0);
    b.settings(&Settings { voxel_dims: [13, 18, 13], max_depth: 66, reference_spp: 4096 });
    b
}

/// The box, its centre wall and the emitter, each face split into n x n quads; returns the
/// builder and the white material.
fn partitioned_box(n: u32) -> (GltfBuilder, u32) {
    let mut b = GltfBuilder::new();
    let diffuse = |b: &mut GltfBuilder, name: &str, albedo: Vec3| {
        b.material(&MaterialDesc::Diffuse { name: name.into(), albedo })
    };
    let white = diffuse(&mut b, "white", Vec3::splat(0.75));
    let red = diffuse(&mut b, "red", Vec3::new(0.63, 0.065, 0.05));
    let green = diffuse(&mut b, "green", Vec3::new(0.14, 0.45, 0.09));
    let light = b.material(&MaterialDesc::Emitter {
        name: "light".into(),
        color: Vec3::new(1.0, 0.8, 0.55),
        strength: 18.0,
        double_sided: false,
    });

    // The box spans [-1, 1] x [0, 2] x [-1, 1], open towards +z where the camera is.
    let (x, y, z) = (Vec3::X * 2.0, Vec3::Y * 2.0, Vec3::Z * 2.0);
    let walls: [(&str, Vec3, Vec3, Vec3, u32); 5] = [
        ("floor", Vec3::new(-1.0, 0.0, 1.0), x, -z, white),
        ("ceiling", Vec3::new(-1.0, 2.0, -1.0), x, z, white),
        ("back wall", Vec3::new(-1.0, 0.0, -1.0), x, y, white),
        ("left wall", Vec3::new(-1.0, 0.0, 1.0), -z, y, red),
        ("right wall", Vec3::new(1.0, 0.0, -1.0), z, y, green),
    ];
    for (name, o, u, v, m) in walls {
        let q = MeshData::quad(o, u, v, n);
        b.mesh(name, &q.positions, Some(&q.normals), &q.indices, m);
    }

    // The centre wall: 2 cm thick, floor to ceiling, from the back wall to z = 0.3.
    let wall = MeshData::cuboid(Vec3::new(-0.01, 0.0, -1.0), Vec3::new(0.01, 2.0, 0.3), n);
    b.mesh("centre wall", &wall.positions, Some(&wall.normals), &wall.indices, white);

    // 0.4 x 0.4 emitter just below the ceiling over the right half, facing down.
    let e = MeshData::quad(Vec3::new(0.3, 1.999, -0.5), Vec3::X * 0.4, Vec3::Z * 0.4, 1);
    b.mesh("light", &e.positions, Some(&e.normals), &e.indices, light);
    (b, white)
}

fn camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 1.0, 3.7), Vec3::new(0.0, 1.0, 0.0), Vec3::Y, 40f32.to_radians())
}
