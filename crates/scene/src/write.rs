//! A small glTF 2.0 writer for the project's own scenes and for tests that need hand-made (and
//! deliberately broken) files. It writes what it is given without validating it, so a test can
//! make a NaN vertex or an out-of-range index; the output is deterministic (sorted JSON keys,
//! shortest float text) so generated scenes are byte-identical run to run.

use crate::types::{Camera, Settings};
use base64::Engine as _;
use glam::Vec3;
use serde_json::{Map, Value, json};

/// A material in the README's encoding.
#[derive(Clone, Debug)]
pub enum MaterialDesc {
    Diffuse {
        name: String,
        albedo: Vec3,
    },
    /// Radiance = `color * strength`; front face only unless `double_sided`.
    Emitter {
        name: String,
        color: Vec3,
        strength: f32,
        double_sided: bool,
    },
    Dielectric {
        name: String,
        ior: f32,
    },
}

#[derive(Default)]
pub struct GltfBuilder {
    materials: Vec<Value>,
    meshes: Vec<Value>,
    nodes: Vec<Value>,
    cameras: Vec<Value>,
    accessors: Vec<Value>,
    views: Vec<Value>,
    bin: Vec<u8>,
    extensions: std::collections::BTreeSet<&'static str>,
    scene_extras: Option<Value>,
    /// Raw JSON merged into the root last, for tests of unsupported features.
    pub root_patch: Map<String, Value>,
}

/// f32 as the shortest decimal that reads back to the same f32 (0.63, not 0.6299999952316284).
fn num(x: f32) -> Value {
    if !x.is_finite() {
        return Value::Null;
    }
    let v: f64 = format!("{x}").parse().expect("f32 display parses as f64");
    json!(v)
}

fn vec(v: Vec3) -> Value {
    json!([num(v.x), num(v.y), num(v.z)])
}

impl GltfBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn material(&mut self, m: &MaterialDesc) -> u32 {
        let v = match m {
            MaterialDesc::Diffuse { name, albedo } => json!({
                "name": name,
                "pbrMetallicRoughness": {
                    "baseColorFactor": [num(albedo.x), num(albedo.y), num(albedo.z), 1.0],
                    "metallicFactor": 0.0, "roughnessFactor": 1.0 }
            }),
            MaterialDesc::Emitter { name, color, strength, double_sided } => {
                self.extensions.insert("KHR_materials_emissive_strength");
                json!({
                    "name": name,
                    "pbrMetallicRoughness": { "baseColorFactor": [0.0, 0.0, 0.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0 },
                    "emissiveFactor": vec(*color),
                    "doubleSided": double_sided,
                    "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": num(*strength) } }
                })
            }
            MaterialDesc::Dielectric { name, ior } => {
                for e in ["KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume"] {
                    self.extensions.insert(e);
                }
                json!({
                    "name": name,
                    "pbrMetallicRoughness": { "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.0 },
                    "extensions": {
                        "KHR_materials_transmission": { "transmissionFactor": 1.0 },
                        "KHR_materials_ior": { "ior": num(*ior) },
                        "KHR_materials_volume": { "thicknessFactor": 1.0 }
                    }
                })
            }
        };
        self.materials.push(v);
        (self.materials.len() - 1) as u32
    }

    fn push_view(&mut self, bytes: &[u8], target: u32) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views.push(
            json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len(), "target": target }),
        );
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    fn vec3_accessor(&mut self, data: &[Vec3], with_bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_array()).flat_map(f32::to_le_bytes).collect();
        let view = self.push_view(&bytes, 34962);
        let mut acc =
            json!({ "bufferView": view, "componentType": 5126, "count": data.len(), "type": "VEC3" });
        if with_bounds {
            let (lo, hi) =
                data.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            acc["min"] = vec(lo);
            acc["max"] = vec(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// A mesh of one triangle-list primitive, instanced by a node with an identity transform.
    pub fn mesh(
        &mut self,
        name: &str,
        positions: &[Vec3],
        normals: Option<&[Vec3]>,
        indices: &[u32],
        material: u32,
    ) {
        self.mesh_with_matrix(name, positions, normals, indices, material, None)
    }

    /// As [`Self::mesh`], with the node's column-major 4x4 matrix.
    pub fn mesh_with_matrix(
        &mut self,
        name: &str,
        positions: &[Vec3],
        normals: Option<&[Vec3]>,
        indices: &[u32],
        material: u32,
        matrix: Option<[f32; 16]>,
    ) {
        let mut attributes = json!({ "POSITION": self.vec3_accessor(positions, true) });
        if let Some(n) = normals {
            attributes["NORMAL"] = json!(self.vec3_accessor(n, false));
        }
        let ibytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.push_view(&ibytes, 34963);
        self.accessors.push(
            json!({ "bufferView": view, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }),
        );
        let idx = self.accessors.len() - 1;
        self.meshes.push(json!({ "name": name, "primitives": [{ "attributes": attributes, "indices": idx, "material": material, "mode": 4 }] }));
        let mut node = json!({ "name": name, "mesh": self.meshes.len() - 1 });
        if let Some(m) = matrix {
            node["matrix"] = Value::Array(m.iter().map(|&x| num(x)).collect());
        }
        self.nodes.push(node);
    }

    /// A perspective camera node looking along `camera.forward`.
    pub fn camera(&mut self, name: &str, camera: &Camera, aspect: f32) {
        self.cameras.push(json!({
            "name": name, "type": "perspective",
            "perspective": { "yfov": num(camera.yfov), "aspectRatio": num(aspect), "znear": 0.01 }
        }));
        // glTF cameras look down -Z with +Y up: the node's rotation maps those to forward/up.
        let z = -camera.forward.normalize();
        let x = camera.up.cross(z).normalize();
        let y = z.cross(x);
        let m = glam::Mat3::from_cols(x, y, z);
        let q = glam::Quat::from_mat3(&m).normalize();
        self.nodes.push(json!({
            "name": name, "camera": self.cameras.len() - 1,
            "translation": vec(camera.position),
            "rotation": [num(q.x), num(q.y), num(q.z), num(q.w)]
        }));
    }

    pub fn settings(&mut self, s: &Settings) {
        self.scene_extras = Some(json!({ "voxguide": {
            "voxel_dims": s.voxel_dims, "max_depth": s.max_depth, "reference_spp": s.reference_spp } }));
    }

    fn root(&self, buffer: Value) -> Value {
        let mut scene = json!({ "name": "scene", "nodes": (0..self.nodes.len()).collect::<Vec<_>>() });
        if let Some(e) = &self.scene_extras {
            scene["extras"] = e.clone();
        }
        let mut root = json!({
            "asset": { "version": "2.0", "generator": "voxguide scene writer" },
            "scene": 0, "scenes": [scene], "nodes": self.nodes, "meshes": self.meshes,
            "materials": self.materials, "accessors": self.accessors, "bufferViews": self.views,
            "buffers": [buffer],
        });
        if !self.cameras.is_empty() {
            root["cameras"] = json!(self.cameras);
        }
        if !self.extensions.is_empty() {
            root["extensionsUsed"] = json!(self.extensions);
        }
        for (k, v) in &self.root_patch {
            root[k] = v.clone();
        }
        root
    }

    /// Binary glTF: a JSON chunk and a BIN chunk.
    pub fn to_glb(&self) -> Vec<u8> {
        let mut bin = self.bin.clone();
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let mut js = serde_json::to_vec(&self.root(json!({ "byteLength": self.bin.len() }))).expect("JSON");
        while js.len() % 4 != 0 {
            js.push(b' ');
        }
        let total = 12 + 8 + js.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(js.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&js);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        out
    }

    /// JSON glTF with the buffer in an external file named `bin_uri` (returned beside it).
    pub fn to_gltf_external(&self, bin_uri: &str) -> (String, Vec<u8>) {
        let js = self.root(json!({ "byteLength": self.bin.len(), "uri": bin_uri }));
        (serde_json::to_string_pretty(&js).expect("JSON"), self.bin.clone())
    }

    /// JSON glTF with the buffer embedded as a base64 data URI.
    pub fn to_gltf_embedded(&self) -> String {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.bin)
        );
        serde_json::to_string_pretty(&self.root(json!({ "byteLength": self.bin.len(), "uri": uri })))
            .expect("JSON")
    }
}
