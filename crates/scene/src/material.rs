//! The README's material encoding, read from glTF's metallic-roughness model and KHR extensions.
//!
//! Only three things are modelled: Lambertian (metallic 0, roughness 1), emitters
//! (`emissiveFactor` x `KHR_materials_emissive_strength`), and smooth dielectrics
//! (`KHR_materials_transmission` = 1 + `KHR_materials_ior`, roughness 0). Anything else that
//! would change the image is an error unless the caller is lenient; anything that would not is
//! a warning. Both are reported once per kind, by name.

use crate::types::{Material, MaterialKind};
use glam::Vec3;
use std::collections::BTreeMap;

/// Collects what the loader cannot model: each distinct feature once, with the names it
/// appeared under, and whether ignoring it changes the image.
#[derive(Default)]
pub(crate) struct Unsupported {
    items: BTreeMap<String, (bool, Vec<String>)>,
}

impl Unsupported {
    /// `changes_image`: ignoring the feature would render something else than the file means.
    pub fn report(&mut self, feature: &str, changes_image: bool, name: &str) {
        let e = self.items.entry(feature.to_string()).or_insert((false, Vec::new()));
        e.0 |= changes_image;
        if !e.1.iter().any(|n| n == name) {
            e.1.push(name.to_string());
        }
    }

    /// The first image-changing feature (as an error message) when not lenient, else warnings.
    pub fn finish(self, lenient: bool) -> Result<Vec<String>, String> {
        let mut warnings = Vec::new();
        for (feature, (changes_image, names)) in self.items {
            let line = format!("{feature} (in {})", list(&names));
            if changes_image && !lenient {
                return Err(line);
            }
            warnings.push(format!("unsupported, ignored: {line}"));
        }
        Ok(warnings)
    }
}

fn list(names: &[String]) -> String {
    const SHOWN: usize = 4;
    let mut s = names.iter().take(SHOWN).map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    s
}

/// A primitive without a material: glTF's default is a white metal, which no one means when
/// they leave it out; a light grey Lambertian is what a user expects to see.
pub(crate) fn default_material() -> Material {
    Material {
        name: "(default)".into(),
        kind: MaterialKind::Diffuse,
        albedo: Vec3::splat(0.8),
        emission: Vec3::ZERO,
        two_sided_emission: false,
        ior: 1.0,
    }
}

pub(crate) fn convert(m: &gltf::Material, un: &mut Unsupported) -> Material {
    let name = m.name().map(str::to_string).unwrap_or_else(|| format!("material {}", m.index().unwrap_or(0)));
    let pbr = m.pbr_metallic_roughness();
    let base = pbr.base_color_factor();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let emission = Vec3::from(m.emissive_factor()) * strength;
    let transmission = m.transmission().map(|t| {
        if t.transmission_texture().is_some() {
            un.report("transmission textures", true, &name);
        }
        t.transmission_factor()
    });

    for (tex, what, changes) in [
        (pbr.base_color_texture().is_some(), "base colour textures", true),
        (m.emissive_texture().is_some(), "emissive textures", true),
        (pbr.metallic_roughness_texture().is_some(), "metallic-roughness textures", true),
        (m.normal_texture().is_some(), "normal maps", false),
        (m.occlusion_texture().is_some(), "occlusion textures", false),
    ] {
        if tex {
            un.report(what, changes, &name);
        }
    }
    if m.alpha_mode() != gltf::material::AlphaMode::Opaque || base[3] < 1.0 {
        un.report("alpha blending and masking", true, &name);
    }
    if m.volume().is_some_and(|v| v.attenuation_distance().is_finite()) {
        un.report("volume attenuation (KHR_materials_volume attenuationDistance)", true, &name);
    }

    let emissive = emission.max_element() > 0.0;
    match transmission {
        Some(t) if t > 0.0 => {
            if t < 1.0 {
                un.report("partial transmission (transmissionFactor between 0 and 1)", true, &name);
            }
            if pbr.roughness_factor() > 0.0 {
                un.report("rough transmission (roughness > 0 on a transmissive material)", true, &name);
            }
            if emissive {
                un.report("emissive dielectrics", true, &name);
            }
            Material {
                name,
                kind: MaterialKind::Dielectric,
                albedo: Vec3::ONE,
                emission: Vec3::ZERO,
                two_sided_emission: false,
                ior: m.ior().unwrap_or(1.5),
            }
        }
        _ => {
            if pbr.metallic_factor() > 0.0 {
                un.report("metallic materials (metallicFactor > 0; glTF's default is 1)", true, &name);
            }
            if pbr.roughness_factor() < 1.0 {
                un.report("glossy reflection (roughness < 1 on a diffuse material)", true, &name);
            }
            Material {
                name,
                kind: MaterialKind::Diffuse,
                albedo: Vec3::new(base[0], base[1], base[2]).clamp(Vec3::ZERO, Vec3::ONE),
                emission: emission.max(Vec3::ZERO),
                two_sided_emission: m.double_sided(),
                ior: 1.0,
            }
        }
    }
}
