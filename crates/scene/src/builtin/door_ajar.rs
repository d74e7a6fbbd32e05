//! Two rooms joined by a door left ajar, in the spirit of Veach's "door ajar" scene (the
//! geometry here is its own). The camera's room has no light: the only emitter is a panel on the
//! far side of the dividing wall, facing away from it into the other room, so no point of the
//! camera's room sees it, and all the light that reaches the camera's room has bounced at least
//! once in the other room and come through the 15 cm gap the door leaf leaves (or over the leaf's
//! top edge). Not a poster scene: nothing in it was tuned for a guide.

use super::mesh::MeshData;
use crate::types::{Camera, Settings};
use crate::write::{GltfBuilder, MaterialDesc};
use glam::{Mat3, Vec3};

/// Both rooms span x in [-2, 2] (4 m) and y in [0, 2.5]; the camera's room is z in [0, 3] (3 m
/// deep), the dividing wall z in [-WALL, 0], the lit room z in [-3 - WALL, -WALL].
const HALF_WIDTH: f32 = 2.0;
const HEIGHT: f32 = 2.5;
const DEPTH: f32 = 3.0;
/// Thickness of the dividing wall.
const WALL: f32 = 0.1;
/// The door opening in the dividing wall: x in [DOOR_X0, DOOR_X1] (0.9 m), y in [0, DOOR_H].
const DOOR_X0: f32 = 0.6;
const DOOR_X1: f32 = 1.5;
const DOOR_H: f32 = 2.0;
/// Distance from the leaf's free edge to the jamb it would close against.
const GAP: f32 = 0.15;
const LEAF_THICKNESS: f32 = 0.04;

pub fn door_ajar() -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let diffuse = |b: &mut GltfBuilder, name: &str, albedo: Vec3| {
        b.material(&MaterialDesc::Diffuse { name: name.into(), albedo })
    };
    let wall = diffuse(&mut b, "wall", Vec3::splat(0.7));
    let ceiling = diffuse(&mut b, "ceiling", Vec3::splat(0.75));
    let floor = diffuse(&mut b, "floor", Vec3::new(0.45, 0.33, 0.22));
    let door = diffuse(&mut b, "door", Vec3::new(0.6, 0.55, 0.45));
    let blue = diffuse(&mut b, "blue box", Vec3::new(0.15, 0.25, 0.55));
    let red = diffuse(&mut b, "red box", Vec3::new(0.6, 0.12, 0.08));
    let grey = diffuse(&mut b, "grey box", Vec3::splat(0.5));
    // Bright enough that the camera's room, lit at two bounces' remove, reads in the preview at
    // exposure 0; the lit room seen through the gap is blown out, as in a photograph.
    let light = b.material(&MaterialDesc::Emitter {
        name: "light".into(),
        color: Vec3::new(1.0, 0.85, 0.65),
        strength: 1600.0,
        double_sided: false,
    });

    // The shell around both rooms, facing in.
    let (w, h) = (HALF_WIDTH, HEIGHT);
    let (zf, zb) = (DEPTH, -DEPTH - WALL); // front (behind the camera) and back
    let (x, y, z) = (Vec3::X * 2.0 * w, Vec3::Y * h, Vec3::Z * (zf - zb));
    let shell: [(&str, Vec3, Vec3, Vec3, u32); 6] = [
        ("floor", Vec3::new(-w, 0.0, zf), x, -z, floor),
        ("ceiling", Vec3::new(-w, h, zb), x, z, ceiling),
        ("back wall", Vec3::new(-w, 0.0, zb), x, y, wall),
        ("front wall", Vec3::new(w, 0.0, zf), -x, y, wall),
        ("left wall", Vec3::new(-w, 0.0, zf), -z, y, wall),
        ("right wall", Vec3::new(w, 0.0, zb), z, y, wall),
    ];
    for (name, o, u, v, m) in shell {
        let q = MeshData::quad(o, u, v, 1);
        b.mesh(name, &q.positions, Some(&q.normals), &q.indices, m);
    }

    // The dividing wall, floor to ceiling, with the door opening left out: three boxes.
    let pieces = [
        ("dividing wall left", Vec3::new(-w, 0.0, -WALL), Vec3::new(DOOR_X0, h, 0.0)),
        ("dividing wall right", Vec3::new(DOOR_X1, 0.0, -WALL), Vec3::new(w, h, 0.0)),
        ("lintel", Vec3::new(DOOR_X0, DOOR_H, -WALL), Vec3::new(DOOR_X1, h, 0.0)),
    ];
    for (name, lo, hi) in pieces {
        let c = MeshData::cuboid(lo, hi, 1);
        b.mesh(name, &c.positions, Some(&c.normals), &c.indices, wall);
    }

    // The leaf, hinged on the right jamb's camera-side edge, swung into the camera's room until
    // its free edge is GAP from the left jamb (a chord of the leaf's swing). It reaches 2 cm past
    // the hinge into the jamb, so that no crack is left along the hinge.
    let leaf_w = DOOR_X1 - DOOR_X0;
    let angle = 2.0 * (GAP / (2.0 * leaf_w)).asin();
    let leaf = MeshData::cuboid(Vec3::new(-leaf_w, 0.0, 0.0), Vec3::new(0.02, DOOR_H, LEAF_THICKNESS), 1)
        .transformed(Mat3::from_rotation_y(angle), Vec3::new(DOOR_X1, 0.0, 0.0));
    b.mesh("door", &leaf.positions, Some(&leaf.normals), &leaf.indices, door);

    // A 1 m x 0.5 m panel 1 cm off the lit room's side of the dividing wall, left of the door,
    // facing -z (away from the wall): every point of the camera's room is behind it.
    let e = MeshData::quad(Vec3::new(-0.2, 1.55, -WALL - 0.01), Vec3::X * -1.0, Vec3::Y * 0.5, 1);
    b.mesh("light", &e.positions, Some(&e.normals), &e.indices, light);

    // A few boxes in the camera's room, and one in the lit room.
    let boxes = [
        ("blue box", Vec3::new(0.5, 0.5, 0.5), 0.35, Vec3::new(-0.3, 0.0, 1.2), blue),
        ("red box", Vec3::new(0.4, 1.1, 0.4), -0.2, Vec3::new(-1.15, 0.0, 0.5), red),
        ("grey box", Vec3::new(0.7, 0.4, 0.5), 0.3, Vec3::new(1.0, 0.0, 1.4), grey),
        ("box in the lit room", Vec3::new(0.7, 0.7, 0.7), 0.5, Vec3::new(0.6, 0.0, -2.0), grey),
    ];
    for (name, size, spin, at, m) in boxes {
        let c = MeshData::cuboid(
            Vec3::new(-size.x / 2.0, 0.0, -size.z / 2.0),
            size * Vec3::new(0.5, 1.0, 0.5),
            1,
        )
        .transformed(Mat3::from_rotation_y(spin), at);
        b.mesh(name, &c.positions, Some(&c.normals), &c.indices, m);
    }

    let cam =
        Camera::look_at(Vec3::new(-1.6, 1.6, 2.9), Vec3::new(0.2, 0.8, 0.4), Vec3::Y, 60f32.to_radians());
    b.camera("camera", &cam, 1.0);
    // 4 x 2.5 x 6.1 m in voxels of about 0.31 m (2,080 voxels).
    b.settings(&Settings { voxel_dims: [13, 8, 20], max_depth: 66, reference_spp: 4096 });
    b
}
