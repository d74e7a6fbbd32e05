// One cell of the radiance volume, shared by volume.wgsl (which writes the levels) and
// cone.wgsl (which reads them). Rust twins: `guide::volume::{VolumeCell, MAX_LEVELS}`
// (layout and constant checked in crates/guide/tests/guide.rs and constants.rs).
//   lp.xyz: radiance leaving towards +x, +y, +z; ln.xyz: towards -x, -y, -z (premultiplied
//   by opacity); ap / an: opacity seen by a viewer on the +axis / -axis side.

// Most mip levels of the volume (the length of cone.wgsl's level table).
const VOLUME_MAX_LEVELS: u32 = 16u;

// The cell's fields as vec4 indices, for readers that bind the volume as array<vec4f> to load
// single components (cone.wgsl); Rust twins `guide::volume::CELL_*`, checked in constants.rs.
const CELL_VEC4S: u32 = 4u;
const CELL_LP: u32 = 0u;
const CELL_LN: u32 = 1u;
const CELL_AP: u32 = 2u;
const CELL_AN: u32 = 3u;

struct Cell {
    lp: vec4f,
    ln: vec4f,
    ap: vec4f,
    an: vec4f,
}
