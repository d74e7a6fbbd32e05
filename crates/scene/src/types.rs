//! The flat scene every other crate consumes. World space, one material per triangle, no
//! hierarchy: the loader resolves node transforms once so that no later stage needs to.

use glam::Vec3;

/// Axis-aligned bounding box. `min > max` on every axis means empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    pub fn new(min: Vec3, max: Vec3) -> Self {
        Aabb { min, max }
    }
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }
}

/// What the renderer models. Anything else in a file is reported as unsupported.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaterialKind {
    /// Lambertian reflection (two-sided); may also emit.
    Diffuse,
    /// Smooth dielectric interface (Fresnel reflection + refraction); never emits.
    Dielectric,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub kind: MaterialKind,
    /// Lambertian albedo (diffuse) or unused (dielectric).
    pub albedo: Vec3,
    /// Emitted radiance (W sr^-1 m^-2 per channel); zero for non-emitters.
    pub emission: Vec3,
    /// Emission from both faces (`doubleSided` on an emitter); otherwise the front face only.
    pub two_sided_emission: bool,
    /// Index of refraction of the inside (dielectric only); outside is vacuum/air = 1.
    pub ior: f32,
}

impl Material {
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

/// One world-space triangle. Winding is counter-clockwise seen from the front face,
/// so the geometric normal is `(p1 - p0) x (p2 - p0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
    /// Unit shading normals per vertex (the geometric normal where the file has none).
    pub n: [Vec3; 3],
    pub material: u32,
}

impl Triangle {
    pub fn geometric_normal(&self) -> Vec3 {
        (self.p[1] - self.p[0]).cross(self.p[2] - self.p[0]).normalize_or_zero()
    }
    pub fn area(&self) -> f32 {
        0.5 * (self.p[1] - self.p[0]).cross(self.p[2] - self.p[0]).length()
    }
}

/// An emissive triangle with the quantities light sampling needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitter {
    pub triangle: u32,
    pub area: f32,
    /// Emitted power: pi * area * luminance-free mean radiance * (2 if two-sided).
    pub power: f32,
}

/// A pinhole camera. `forward` and `up` are unit and orthogonal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub forward: Vec3,
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub yfov: f32,
    /// Width / height the file asks for, if any; the render size decides otherwise.
    pub aspect: Option<f32>,
}

impl Camera {
    pub fn look_at(position: Vec3, target: Vec3, up: Vec3, yfov: f32) -> Self {
        let forward = (target - position).normalize();
        let right = forward.cross(up).normalize();
        Camera { position, forward, up: right.cross(forward), yfov, aspect: None }
    }
}

/// Per-scene settings read from the scene's `extras` (see the README), with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub voxel_dims: [u32; 3],
    pub max_depth: u32,
    pub reference_spp: u32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { voxel_dims: [16, 16, 16], max_depth: 16, reference_spp: 4096 }
    }
}

/// A loaded, validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub triangles: Vec<Triangle>,
    pub materials: Vec<Material>,
    pub emitters: Vec<Emitter>,
    pub camera: Camera,
    pub bounds: Aabb,
    pub settings: Settings,
    /// One line per thing the loader ignored or repaired, each reported once.
    pub warnings: Vec<String>,
}

/// Every emissive triangle with its area and power (`pi * area * mean radiance`, twice that
/// when it emits from both faces).
pub fn emitters_of(triangles: &[Triangle], materials: &[Material]) -> Vec<Emitter> {
    triangles
        .iter()
        .enumerate()
        .filter_map(|(i, t)| {
            let m = &materials[t.material as usize];
            m.is_emissive().then(|| {
                let area = t.area();
                let sides = if m.two_sided_emission { 2.0 } else { 1.0 };
                let power = std::f32::consts::PI * area * sides * m.emission.element_sum() / 3.0;
                Emitter { triangle: i as u32, area, power }
            })
        })
        .collect()
}

impl Scene {
    /// A scene from its parts, with emitters and bounds derived; no validation (the loader
    /// validates files; tests use this to build cases a file could not hold).
    pub fn from_parts(
        triangles: Vec<Triangle>,
        materials: Vec<Material>,
        camera: Camera,
        settings: Settings,
    ) -> Scene {
        let emitters = emitters_of(&triangles, &materials);
        let mut bounds = Aabb::EMPTY;
        triangles.iter().flat_map(|t| t.p).filter(|p| p.is_finite()).for_each(|p| bounds.grow(p));
        Scene { triangles, materials, emitters, camera, bounds, settings, warnings: Vec::new() }
    }

    pub fn is_emissive(&self, tri: &Triangle) -> bool {
        self.materials[tri.material as usize].is_emissive()
    }
    pub fn total_power(&self) -> f32 {
        self.emitters.iter().map(|e| e.power).sum()
    }

    /// Whether any material is a smooth dielectric: light that crosses one cannot be reached
    /// by next-event estimation, which decides how guides and references are made.
    pub fn has_dielectric(&self) -> bool {
        self.materials.iter().any(|m| m.kind == crate::MaterialKind::Dielectric)
    }
}
