//! A scene as Mitsuba 3 reads it, for `cargo xtask speed --mitsuba`: one binary PLY per material
//! (the triangles with their shading normals) and an XML file with the same camera, materials,
//! emitters and path integrator settings, so that both renderers solve the same problem.
//!
//! Our diffuse BSDF reflects on both sides, so it becomes Mitsuba's `twosided` diffuse; our
//! emitters emit from the front face unless two-sided, as Mitsuba's `area` emitter does from
//! its front face only (a two-sided emitter is refused rather than rendered differently).

use anyhow::{Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes `scene.xml` and its meshes into `dir`; returns the XML's path.
pub fn write_scene(
    scene: &scene::Scene,
    dir: &Path,
    size: u32,
    max_depth: u32,
    rr_depth: u32,
) -> Result<PathBuf> {
    let mut xml = String::from("<scene version=\"3.0.0\">\n");
    let _ = writeln!(
        xml,
        "  <integrator type=\"path\"><integer name=\"max_depth\" value=\"{max_depth}\"/><integer name=\"rr_depth\" value=\"{rr_depth}\"/></integrator>"
    );
    xml += &sensor(&scene.camera, size);
    for (i, m) in scene.materials.iter().enumerate() {
        let tris: Vec<&scene::Triangle> =
            scene.triangles.iter().filter(|t| t.material as usize == i).collect();
        if tris.is_empty() {
            continue;
        }
        if m.is_emissive() && m.two_sided_emission {
            bail!("material {:?} emits from both faces; Mitsuba's area emitter emits from one", m.name);
        }
        let file = format!("mesh{i}.ply");
        std::fs::write(dir.join(&file), ply(&tris))?;
        let _ = writeln!(xml, "  <shape type=\"ply\"><string name=\"filename\" value=\"{file}\"/>");
        xml += &bsdf(m);
        if m.is_emissive() {
            let e = m.emission;
            let _ = writeln!(
                xml,
                "    <emitter type=\"area\"><rgb name=\"radiance\" value=\"{}, {}, {}\"/></emitter>",
                e.x, e.y, e.z
            );
        }
        xml += "  </shape>\n";
    }
    xml += "</scene>\n";
    let path = dir.join("scene.xml");
    std::fs::write(&path, xml)?;
    Ok(path)
}

fn sensor(cam: &scene::Camera, size: u32) -> String {
    let (o, t, u) = (cam.position, cam.position + cam.forward, cam.up);
    format!(
        "  <sensor type=\"perspective\"><float name=\"fov\" value=\"{}\"/><string name=\"fov_axis\" value=\"y\"/>\n    \
         <transform name=\"to_world\"><lookat origin=\"{}, {}, {}\" target=\"{}, {}, {}\" up=\"{}, {}, {}\"/></transform>\n    \
         <sampler type=\"independent\"/>\n    \
         <film type=\"hdrfilm\"><integer name=\"width\" value=\"{size}\"/><integer name=\"height\" value=\"{size}\"/><rfilter type=\"box\"/></film>\n  </sensor>\n",
        cam.yfov.to_degrees(),
        o.x,
        o.y,
        o.z,
        t.x,
        t.y,
        t.z,
        u.x,
        u.y,
        u.z
    )
}

fn bsdf(m: &scene::Material) -> String {
    match m.kind {
        scene::MaterialKind::Diffuse => {
            let a = m.albedo;
            format!(
                "    <bsdf type=\"twosided\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"{}, {}, {}\"/></bsdf></bsdf>\n",
                a.x, a.y, a.z
            )
        }
        scene::MaterialKind::Dielectric => format!(
            "    <bsdf type=\"dielectric\"><float name=\"int_ior\" value=\"{}\"/><float name=\"ext_ior\" value=\"1\"/></bsdf>\n",
            m.ior
        ),
    }
}

/// Binary little-endian PLY, three vertices per triangle (position and shading normal).
fn ply(tris: &[&scene::Triangle]) -> Vec<u8> {
    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        3 * tris.len(),
        tris.len()
    );
    let mut b = header.into_bytes();
    for t in tris {
        for k in 0..3 {
            for x in t.p[k].to_array().into_iter().chain(t.n[k].to_array()) {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    for i in 0..tris.len() as i32 {
        b.push(3);
        for k in 0..3 {
            b.extend_from_slice(&(3 * i + k).to_le_bytes());
        }
    }
    b
}
