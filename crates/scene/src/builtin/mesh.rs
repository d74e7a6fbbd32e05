//! Indexed triangle meshes built procedurally for the shipped scenes. Counter-clockwise winding
//! faces the side the shape's normal points to, as glTF requires.

use glam::{Mat3, Vec3};

#[derive(Clone, Default)]
pub struct MeshData {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub indices: Vec<u32>,
}

impl MeshData {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn append(&mut self, other: &MeshData) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// A `nu x nv` grid of quads over `origin + s*u + t*v`, `s, t` in [0, 1], facing `u x v`,
    /// its vertices placed by `f(s, t) -> (position, normal)`.
    pub fn grid(nu: u32, nv: u32, f: impl Fn(f32, f32) -> (Vec3, Vec3)) -> MeshData {
        let mut m = MeshData::default();
        for j in 0..=nv {
            for i in 0..=nu {
                let (p, n) = f(i as f32 / nu as f32, j as f32 / nv as f32);
                m.positions.push(p);
                m.normals.push(n);
            }
        }
        let row = nu + 1;
        for j in 0..nv {
            for i in 0..nu {
                let a = j * row + i;
                let (b, c, d) = (a + 1, a + row + 1, a + row);
                m.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        m
    }

    /// A flat parallelogram `origin + s*u + t*v` tessellated `n x n`, facing `u x v`.
    pub fn quad(origin: Vec3, u: Vec3, v: Vec3, n: u32) -> MeshData {
        let normal = u.cross(v).normalize();
        Self::grid(n, n, |s, t| (origin + s * u + t * v, normal))
    }

    /// An axis-aligned box with outward faces, the two faces normal to `x` tessellated `nx x nx`.
    pub fn cuboid(min: Vec3, max: Vec3, nx: u32) -> MeshData {
        let d = max - min;
        let (ex, ey, ez) = (Vec3::X * d.x, Vec3::Y * d.y, Vec3::Z * d.z);
        let mut m = MeshData::default();
        m.append(&Self::quad(min + ex, ey, ez, nx)); // +x
        m.append(&Self::quad(min, ez, ey, nx)); // -x
        m.append(&Self::quad(min + ey, ez, ex, 1)); // +y
        m.append(&Self::quad(min, ex, ez, 1)); // -y
        m.append(&Self::quad(min + ez, ex, ey, 1)); // +z
        m.append(&Self::quad(min, ey, ex, 1)); // -z
        m
    }

    /// A UV sphere with smooth normals; the poles are fans.
    pub fn sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> MeshData {
        use std::f32::consts::PI;
        let mut m = MeshData::default();
        for j in 0..=rings {
            let theta = PI * j as f32 / rings as f32;
            for i in 0..=segments {
                let phi = 2.0 * PI * i as f32 / segments as f32;
                let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
                m.positions.push(center + radius * n);
                m.normals.push(n);
            }
        }
        let row = segments + 1;
        for j in 0..rings {
            for i in 0..segments {
                let a = j * row + i;
                let (b, c, d) = (a + 1, a + row + 1, a + row);
                if j != 0 {
                    m.indices.extend_from_slice(&[a, d, b]);
                }
                if j != rings - 1 {
                    m.indices.extend_from_slice(&[b, d, c]);
                }
            }
        }
        m
    }

    /// An icosphere subdivided `levels` times, each vertex moved along its direction by
    /// `radius(dir)`, with normals from the faces (rocks are faceted).
    pub fn icosphere(levels: u32, radius: impl Fn(Vec3) -> f32) -> MeshData {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut v: Vec<Vec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
        let mut f: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid = std::collections::HashMap::new();
            let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vec3>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    v.push((v[a as usize] + v[b as usize]).normalize());
                    (v.len() - 1) as u32
                })
            };
            f = f
                .iter()
                .flat_map(|&[a, b, c]| {
                    let (ab, bc, ca) =
                        (midpoint(a, b, &mut v), midpoint(b, c, &mut v), midpoint(c, a, &mut v));
                    [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
                })
                .collect();
        }
        let p: Vec<Vec3> = v.iter().map(|&d| d * radius(d)).collect();
        let mut m = MeshData::default();
        for [a, b, c] in f {
            let tri = [p[a as usize], p[b as usize], p[c as usize]];
            let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
            for q in tri {
                m.indices.push(m.positions.len() as u32);
                m.positions.push(q);
                m.normals.push(n);
            }
        }
        m
    }

    pub fn transformed(mut self, rot: Mat3, offset: Vec3) -> MeshData {
        self.positions.iter_mut().for_each(|p| *p = rot * *p + offset);
        let nm = rot.inverse().transpose();
        self.normals.iter_mut().for_each(|n| *n = (nm * *n).normalize());
        self
    }
}

/// Integer hash to [0, 1): deterministic noise for the generators (no RNG state to keep).
pub fn hash01(x: u32) -> f32 {
    let mut h = x.wrapping_mul(747796405).wrapping_add(2891336453);
    h = ((h >> ((h >> 28) + 4)) ^ h).wrapping_mul(277803737);
    h = (h >> 22) ^ h;
    (h >> 8) as f32 / 16777216.0
}
