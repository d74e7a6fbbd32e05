//! Per-scene settings in the glTF scene's `extras`:
//! `{"voxguide": {"voxel_dims": [13, 18, 13], "max_depth": 66, "reference_spp": 4096}}`.
//! Every key is optional; a present key with a wrong type or range is an error, since silently
//! using a default would make an experiment differ from what the file says.

use crate::error::Problem;
use crate::types::Settings;
use serde_json::Value;

pub(crate) fn read(doc: &gltf::Document) -> Result<Settings, Problem> {
    let mut s = Settings::default();
    let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Ok(s);
    };
    let Some(raw) = scene.extras() else {
        return Ok(s);
    };
    let v: Value = serde_json::from_str(raw.get()).map_err(|e| Problem::Settings(e.to_string()))?;
    let Some(v) = v.get("voxguide") else {
        return Ok(s);
    };
    let uint = |key: &str, lo: u64, hi: u64| -> Result<Option<u32>, Problem> {
        match v.get(key) {
            None => Ok(None),
            Some(x) => match x.as_u64() {
                Some(n) if (lo..=hi).contains(&n) => Ok(Some(n as u32)),
                _ => Err(Problem::Settings(format!("'{key}' must be an integer in {lo}..={hi}, got {x}"))),
            },
        }
    };
    if let Some(d) = v.get("voxel_dims") {
        let dims: Option<Vec<u32>> = d.as_array().filter(|a| a.len() == 3).map(|a| {
            a.iter()
                .filter_map(|x| x.as_u64())
                .filter(|&n| (1..=256).contains(&n))
                .map(|n| n as u32)
                .collect()
        });
        match dims {
            Some(d) if d.len() == 3 => s.voxel_dims = [d[0], d[1], d[2]],
            _ => {
                return Err(Problem::Settings(format!(
                    "'voxel_dims' must be three integers in 1..=256, got {d}"
                )));
            }
        }
    }
    if let Some(n) = uint("max_depth", 1, 1024)? {
        s.max_depth = n;
    }
    if let Some(n) = uint("reference_spp", 1, 1 << 24)? {
        s.reference_spp = n;
    }
    Ok(s)
}
