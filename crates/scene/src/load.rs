//! glTF / glb to [`Scene`], with every check a user needs to get a clear one-line error
//! instead of a panic or a silently wrong image.

use crate::error::{LoadError, Problem};
use crate::material::{self, Unsupported};
use crate::settings;
use crate::types::*;
use base64::Engine as _;
use glam::{Mat3, Mat4, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};
use std::path::Path;

/// What the caller may add to or relax about a file.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Used when the file has no camera, and instead of the file's camera when given.
    pub camera: Option<Camera>,
    /// Turn image-changing unsupported features into warnings.
    pub lenient: bool,
}

/// Loads a `.gltf` (external or embedded buffers) or `.glb` file.
pub fn load(path: &Path, opts: &LoadOptions) -> Result<Scene, LoadError> {
    let bytes = std::fs::read(path).map_err(|e| LoadError::new(path, Problem::Io(e)))?;
    load_bytes(&bytes, path, opts)
}

/// Loads from memory; `path` names the file in messages and is the base for relative URIs.
pub fn load_bytes(bytes: &[u8], path: &Path, opts: &LoadOptions) -> Result<Scene, LoadError> {
    let err = |p| LoadError::new(path, p);
    let looks_like =
        bytes.starts_with(b"glTF") || bytes.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{');
    if !looks_like {
        return Err(err(Problem::NotGltf));
    }
    if bytes.starts_with(b"glTF") && bytes.len() >= 12 {
        let declared = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        if bytes.len() < declared {
            return Err(err(Problem::Truncated { declared, actual: bytes.len() }));
        }
    }
    check_version(bytes).map_err(err)?;
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| {
        err(match e {
            gltf::Error::Io(e) => Problem::Io(e),
            e => Problem::Invalid(e.to_string()),
        })
    })?;
    let buffers = load_buffers(&gltf, path).map_err(err)?;
    build(&gltf.document, &buffers, opts).map_err(err)
}

/// glTF 1.0 (and any other major version) has another schema: parsed as 2.0 it would load
/// silently wrong or fail with an unrelated message, so the declared version is read first.
fn check_version(bytes: &[u8]) -> Result<(), Problem> {
    if bytes.starts_with(b"glTF") && bytes.len() >= 8 {
        let container = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]);
        if container != 2 {
            return Err(Problem::UnsupportedVersion(format!("binary container version {container}")));
        }
    }
    match declared_version(json_of(bytes)) {
        Some(v) if !is_major_2(&v) => Err(Problem::UnsupportedVersion(format!("asset.version \"{v}\""))),
        _ => Ok(()),
    }
}

/// The JSON text of a `.gltf` file or of a `.glb` file's first chunk (empty if it is cut short).
fn json_of(bytes: &[u8]) -> &[u8] {
    if !bytes.starts_with(b"glTF") {
        return bytes;
    }
    let len = bytes.get(12..16).map_or(0, |b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    bytes.get(20..20 + len).unwrap_or(&[])
}

/// `asset.version` as written, or `None` when the JSON is too broken to say (the full parse
/// then reports what is wrong with it).
fn declared_version(json: &[u8]) -> Option<String> {
    #[derive(serde::Deserialize)]
    struct Root {
        asset: Asset,
    }
    #[derive(serde::Deserialize)]
    struct Asset {
        version: serde_json::Value,
    }
    let v = serde_json::from_slice::<Root>(json).ok()?.asset.version;
    Some(v.as_str().map_or_else(|| v.to_string(), str::to_string))
}

/// "2.0", "2.1", ...: minor versions are backwards compatible by the specification.
fn is_major_2(version: &str) -> bool {
    version.split('.').next().is_some_and(|major| major.trim().parse::<u32>() == Ok(2))
}

fn load_buffers(gltf: &gltf::Gltf, path: &Path) -> Result<Vec<Vec<u8>>, Problem> {
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for b in gltf.document.buffers() {
        let index = b.index();
        let missing =
            |uri: &str, reason: String| Problem::MissingBuffer { index, uri: uri.to_string(), reason };
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or_else(|| missing("GLB BIN chunk", "the file has no BIN chunk".into()))?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                let payload = uri
                    .split_once(";base64,")
                    .map(|(_, d)| d)
                    .ok_or_else(|| missing("data URI", "only base64 data URIs are supported".into()))?;
                base64::engine::general_purpose::STANDARD
                    .decode(payload)
                    .map_err(|e| missing("data URI", e.to_string()))?
            }
            gltf::buffer::Source::Uri(uri) => {
                let decoded = percent_decode(uri);
                std::fs::read(base.join(&decoded)).map_err(|e| missing(uri, e.to_string()))?
            }
        };
        if data.len() < b.length() {
            return Err(Problem::ShortBuffer { index, declared: b.length(), actual: data.len() });
        }
        out.push(data);
    }
    Ok(out)
}

/// URIs in glTF are percent-encoded; file names with spaces are common in exported files.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Some(v) =
                std::str::from_utf8(&b[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok())
            {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Supported extensions; anything else listed in `extensionsUsed` is reported.
const SUPPORTED_EXTENSIONS: &[&str] = &[
    "KHR_materials_emissive_strength",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_materials_volume",
];

fn build(doc: &gltf::Document, buffers: &[Vec<u8>], opts: &LoadOptions) -> Result<Scene, Problem> {
    let mut un = Unsupported::default();
    let mut warnings = Vec::new();
    for ext in doc.extensions_used() {
        if !SUPPORTED_EXTENSIONS.contains(&ext) {
            let changes = ext.starts_with("KHR_lights")
                || ext.starts_with("KHR_materials")
                || ext == "KHR_texture_transform";
            un.report(&format!("extension {ext}"), changes, "extensionsUsed");
        }
    }
    if doc.animations().next().is_some() {
        un.report("animations (the rest pose is rendered)", false, "animations");
    }

    let mut materials: Vec<Material> = doc.materials().map(|m| material::convert(&m, &mut un)).collect();
    let default_index = materials.len() as u32;
    let mut default_used = false;

    let mut triangles = Vec::new();
    let mut cameras = Vec::new();
    let mut degenerate = 0usize;

    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            // No scene object: every node that is nobody's child is a root.
            let mut is_child = vec![false; doc.nodes().len()];
            doc.nodes().for_each(|n| n.children().for_each(|c| is_child[c.index()] = true));
            doc.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    let mut stack: Vec<(gltf::Node, Mat4, usize)> =
        roots.into_iter().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 256 {
            return Err(Problem::Invalid("node hierarchy deeper than 256 (a cycle?)".into()));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        let node_name = node.name().map(str::to_string).unwrap_or_else(|| format!("node {}", node.index()));
        if node.skin().is_some() {
            un.report("skins (the bind pose is rendered)", false, &node_name);
        }
        if let Some(cam) = node.camera() {
            cameras.push((node_name.clone(), cam, world));
        }
        if let Some(mesh) = node.mesh() {
            let mesh_name =
                mesh.name().map(str::to_string).unwrap_or_else(|| format!("mesh {}", mesh.index()));
            for prim in mesh.primitives() {
                if prim.mode() != Mode::Triangles {
                    un.report(&format!("primitive mode {:?}", prim.mode()), true, &mesh_name);
                    continue;
                }
                if prim.morph_targets().next().is_some() {
                    un.report("morph targets (the base shape is rendered)", false, &mesh_name);
                }
                let material = match prim.material().index() {
                    Some(i) => i as u32,
                    None => {
                        default_used = true;
                        default_index
                    }
                };
                degenerate += read_primitive(&prim, &mesh_name, buffers, world, material, &mut triangles)?;
            }
        }
        for c in node.children() {
            stack.push((c, world, depth + 1));
        }
    }
    if default_used {
        materials.push(material::default_material());
        warnings.push("primitives without a material are rendered as a light grey Lambertian".into());
    }
    warnings.extend(un.finish(opts.lenient).map_err(Problem::Unsupported)?);
    if degenerate > 0 {
        warnings.push(format!("dropped {degenerate} degenerate (zero-area) triangles"));
    }
    if triangles.is_empty() {
        return Err(Problem::NoTriangles);
    }

    if !triangles.iter().any(|t| materials[t.material as usize].is_emissive()) {
        return Err(Problem::NoEmitter);
    }

    let camera = match (opts.camera, cameras.first()) {
        (Some(c), _) => c,
        (None, Some((name, cam, world))) => {
            if cameras.len() > 1 {
                warnings.push(format!("{} cameras in the file; using '{name}'", cameras.len()));
            }
            convert_camera(cam, *world, name)?
        }
        (None, None) => return Err(Problem::NoCamera),
    };

    let settings = settings::read(doc)?;
    let mut scene = Scene::from_parts(triangles, materials, camera, settings);
    scene.warnings = warnings;
    Ok(scene)
}

fn convert_camera(cam: &gltf::Camera, world: Mat4, name: &str) -> Result<Camera, Problem> {
    let gltf::camera::Projection::Perspective(p) = cam.projection() else {
        return Err(Problem::Unsupported(format!("orthographic camera '{name}'")));
    };
    let position = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
    let up = world.transform_vector3(Vec3::Y);
    let up = (up - forward * up.dot(forward)).normalize_or_zero();
    let fov_ok = p.yfov().is_finite() && p.yfov() > 0.0 && p.yfov() < std::f32::consts::PI;
    if forward == Vec3::ZERO || up == Vec3::ZERO || !position.is_finite() || !fov_ok {
        return Err(Problem::Invalid(format!("camera '{name}' has a degenerate transform or field of view")));
    }
    Ok(Camera { position, forward, up, yfov: p.yfov(), aspect: p.aspect_ratio() })
}

fn check_accessor(acc: &gltf::Accessor, mesh: &str, what: &str, ok: bool) -> Result<(), Problem> {
    let bad = |w: String| Problem::BadAccessor { mesh: mesh.to_string(), what: w };
    if !ok {
        return Err(bad(format!("{what} accessor has type {:?} {:?}", acc.dimensions(), acc.data_type())));
    }
    if acc.count() == 0 {
        return Err(bad(format!("{what} accessor is empty")));
    }
    if acc.sparse().is_some() {
        return Err(bad(format!("sparse {what} accessors are not supported")));
    }
    if acc.view().is_none() {
        return Err(bad(format!("{what} accessor has no buffer view")));
    }
    Ok(())
}

/// Appends the primitive's world-space triangles; returns how many degenerate ones it dropped.
fn read_primitive(
    prim: &gltf::Primitive,
    mesh: &str,
    buffers: &[Vec<u8>],
    world: Mat4,
    material: u32,
    out: &mut Vec<Triangle>,
) -> Result<usize, Problem> {
    let bad = |w: &str| Problem::BadAccessor { mesh: mesh.to_string(), what: w.to_string() };
    let pos_acc = prim.get(&Semantic::Positions).ok_or_else(|| bad("primitive has no POSITION"))?;
    let is_vec3_f32 =
        |a: &gltf::Accessor| a.dimensions() == Dimensions::Vec3 && a.data_type() == DataType::F32;
    check_accessor(&pos_acc, mesh, "POSITION", is_vec3_f32(&pos_acc))?;
    let nrm_acc = prim.get(&Semantic::Normals);
    if let Some(a) = &nrm_acc {
        check_accessor(a, mesh, "NORMAL", is_vec3_f32(a))?;
    }
    if let Some(a) = prim.indices() {
        let ok = a.dimensions() == Dimensions::Scalar
            && matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32);
        check_accessor(&a, mesh, "indices", ok)?;
    }

    let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
    let out_of_buffer = || bad("accessor reaches past the end of its buffer view or buffer");
    let positions: Vec<Vec3> = reader.read_positions().ok_or_else(out_of_buffer)?.map(Vec3::from).collect();
    if let Some((vertex, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(Problem::NonFinite { mesh: mesh.to_string(), vertex, value: format!("{p}") });
    }
    let normals: Option<Vec<Vec3>> = match nrm_acc {
        Some(_) => Some(reader.read_normals().ok_or_else(out_of_buffer)?.map(Vec3::from).collect()),
        None => None,
    };
    let indices: Vec<u32> = match prim.indices() {
        Some(_) => reader.read_indices().ok_or_else(out_of_buffer)?.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if let Some(&index) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(Problem::IndexOutOfRange { mesh: mesh.to_string(), index, vertices: positions.len() });
    }
    if indices.len() % 3 != 0 {
        return Err(bad("index count is not a multiple of 3"));
    }

    let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
    // A mirroring transform flips the winding; swapping two vertices keeps the front face.
    let flip = Mat3::from_mat4(world).determinant() < 0.0;
    let mut degenerate = 0;
    for tri in indices.chunks_exact(3) {
        let mut idx = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if flip {
            idx.swap(1, 2);
        }
        let p = idx.map(|i| world.transform_point3(positions[i]));
        if !p.iter().all(|v| v.is_finite()) {
            return Err(Problem::NonFinite {
                mesh: mesh.to_string(),
                vertex: idx[0],
                value: "after the node transform".into(),
            });
        }
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        let longest = (p[1] - p[0])
            .length_squared()
            .max((p[2] - p[1]).length_squared())
            .max((p[0] - p[2]).length_squared());
        // Zero area, or a sliver whose normal is pure rounding noise.
        if !(cross.length() > 1e-7 * longest) {
            degenerate += 1;
            continue;
        }
        let ng = cross.normalize();
        let n = idx.map(|i| match &normals {
            Some(ns) => {
                let n = (normal_matrix * ns[i]).normalize_or_zero();
                if n.is_finite() && n != Vec3::ZERO { n } else { ng }
            }
            None => ng,
        });
        out.push(Triangle { p, n, material });
    }
    Ok(degenerate)
}

#[cfg(test)]
mod tests {
    #[test]
    fn percent_decoding() {
        assert_eq!(super::percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(super::percent_decode("plain.bin"), "plain.bin");
        assert_eq!(super::percent_decode("bad%2"), "bad%2");
    }

    #[test]
    fn major_version_2_only() {
        for ok in ["2.0", "2.1", "2.10"] {
            assert!(super::is_major_2(ok), "{ok}");
        }
        for bad in ["1.0", "1", "3.0", "20.0", "", "two"] {
            assert!(!super::is_major_2(bad), "{bad}");
        }
    }
}
