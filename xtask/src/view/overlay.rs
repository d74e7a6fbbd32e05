//! What the viewer draws over the tone-mapped image, on the CPU in 8-bit sRGB: the guide's
//! voxel tags and per-voxel alpha at each pixel's first hit, the record of the voxel under the
//! cursor as a 16 x 8 heat map, and a line of text (spp, ms, FPS) in an 8 x 8 bitmap font.
//!
//! A pixel's voxel is found the way the path tracer finds its first vertex's: the pixel
//! centre's camera ray (the kernel's formula, unjittered) traced through the CPU twin of its
//! BVH, then `voxel_index` of the hit point as in shaders/pathtrace.wgsl.

use glam::Vec3;
use record::IrradianceRecord;
use voxel::{CAUSTIC, EMITTER, LIT, OCCUPIED, VoxelGrid};

/// The overlays; any combination can be on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Each pixel's first-hit voxel coloured by its tags.
    Tags,
    /// Each pixel's first-hit voxel's guide weight: alpha where its record is not empty, else 0.
    Alpha,
    /// The record of the voxel under the cursor, as a heat map in the corner.
    Record,
}

/// A pixel's first hit: nothing, a point outside the guide's grid, or a voxel (linear index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Primary {
    Miss,
    Outside,
    Voxel(usize),
}

/// Casts the pixel-centre rays of a camera through the scene's BVH.
pub struct Picker {
    bvh: tracer::Bvh,
}

impl Picker {
    pub fn new(scene: &scene::Scene) -> Picker {
        Picker { bvh: tracer::Bvh::build(&scene.triangles) }
    }

    /// Every pixel's [`Primary`], row-major from the top row.
    pub fn primaries(&self, cam: &scene::Camera, size: (u32, u32), grid: &VoxelGrid) -> Vec<Primary> {
        let (w, h) = size;
        let mut out = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let d = tracer::render::camera_dir(cam, size, x as f32 + 0.5, y as f32 + 0.5);
                out.push(match self.bvh.intersect(cam.position, d, f32::INFINITY) {
                    None => Primary::Miss,
                    Some(hit) => {
                        voxel_index(grid, cam.position + d * hit.t).map_or(Primary::Outside, Primary::Voxel)
                    }
                });
            }
        }
        out
    }
}

/// shaders/pathtrace.wgsl's `voxel_index`: the voxel holding `p`, or `None` outside the grid.
pub(crate) fn voxel_index(grid: &VoxelGrid, p: Vec3) -> Option<usize> {
    let c = ((p - grid.bounds.min) * grid.voxel_size().recip()).floor();
    let d = grid.dims;
    let inside = (0..3).all(|k| c[k] >= 0.0 && c[k] < d[k] as f32);
    inside.then(|| grid.linear_index([c.x as u32, c.y as u32, c.z as u32]))
}

/// An 8-bit RGB image to draw on.
pub struct Canvas {
    pub w: u32,
    pub h: u32,
    pub px: Vec<u8>,
}

impl Canvas {
    /// Mixes `c` into pixel `(x, y)` with weight `k` (1 replaces it); outside pixels are ignored.
    pub fn blend(&mut self, x: u32, y: u32, c: [u8; 3], k: f32) {
        if x < self.w && y < self.h {
            let i = 3 * (y * self.w + x) as usize;
            for (p, c) in self.px[i..i + 3].iter_mut().zip(c) {
                *p = (*p as f32 * (1.0 - k) + c as f32 * k + 0.5) as u8;
            }
        }
    }

    fn rect(&mut self, x0: u32, y0: u32, w: u32, h: u32, c: [u8; 3], k: f32) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.blend(x, y, c, k);
            }
        }
    }

    /// `text` in the 8 x 8 font scaled by `s`, white on a darkened box, top-left at `(x, y)`.
    pub fn text(&mut self, x: u32, y: u32, s: u32, text: &str) {
        let n = text.chars().count() as u32;
        self.rect(x, y, n * 8 * s + 2, 8 * s + 2, [0, 0, 0], 0.6);
        for (i, ch) in text.chars().enumerate() {
            let glyph = font8x8::legacy::BASIC_LEGACY.get(ch as usize).copied().unwrap_or([0; 8]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in (0..8).filter(|c| bits & (1 << c) != 0) {
                    let (gx, gy) = (x + 1 + (i as u32 * 8 + col) * s, y + 1 + row as u32 * s);
                    self.rect(gx, gy, s, s, [255, 255, 255], 1.0);
                }
            }
        }
    }

    /// Colours every pixel whose first hit is a voxel by `colour` of that voxel, with weight `k`.
    fn map(&mut self, primaries: &[Primary], k: f32, colour: impl Fn(Primary) -> Option<[u8; 3]>) {
        for (i, p) in primaries.iter().enumerate() {
            if let Some(c) = colour(*p) {
                self.blend(i as u32 % self.w, i as u32 / self.w, c, k);
            }
        }
    }
}

/// `guide`'s tag picture colours: emitter white, caustic-lit cyan, directly lit yellow,
/// occupied grey, empty dark.
fn tag_colour(bits: u32) -> [u8; 3] {
    match bits {
        b if b & EMITTER != 0 => [255, 255, 255],
        b if b & CAUSTIC != 0 => [40, 220, 230],
        b if b & LIT != 0 => [250, 200, 40],
        b if b & OCCUPIED != 0 => [120, 120, 120],
        _ => [28, 28, 32],
    }
}

/// Tag colours over the image, with each voxel's outline (where the pixel to the right or
/// below has another first-hit voxel) darkened so that the grid shows.
pub fn tags(c: &mut Canvas, primaries: &[Primary], tags: &voxel::VoxelTags) {
    c.map(primaries, 0.55, |p| match p {
        Primary::Voxel(v) => Some(tag_colour(tags.bits[v])),
        _ => None,
    });
    let (w, h) = (c.w as usize, c.h as usize);
    for (i, p) in primaries.iter().enumerate() {
        let (x, y) = (i % w, i / w);
        let edge = (x + 1 < w && primaries[i + 1] != *p) || (y + 1 < h && primaries[i + w] != *p);
        if edge && matches!(p, Primary::Voxel(_)) {
            c.blend(x as u32, y as u32, [0, 0, 0], 0.5);
        }
    }
}

/// The mixture weight the guided tracer gives a voxel: `alpha` where its record is not empty,
/// 0 where it is (and outside the grid). The kernel also zeroes it at a vertex whose normal's
/// hemisphere holds no level of the record; this map is the per-voxel value.
pub fn alpha(c: &mut Canvas, primaries: &[Primary], records: &[IrradianceRecord], alpha: f32) {
    let weight = |p: Primary| match p {
        Primary::Voxel(v) if !records[v].is_empty() => alpha,
        _ => 0.0,
    };
    c.map(primaries, 0.7, |p| (p != Primary::Miss).then(|| eval::errormap::viridis(weight(p))));
    let s = 8 * text_scale(c.w);
    let (x, y) = (c.w.saturating_sub(7 * s + 4), c.h.saturating_sub(2 * s + 6));
    c.rect(x, y, s, s, eval::errormap::viridis(alpha), 1.0);
    c.text(x + s + 2, y, s / 8, &format!("{alpha:.2}"));
    c.rect(x, y + s + 3, s, s, eval::errormap::viridis(0.0), 1.0);
    c.text(x + s + 2, y + s + 3, s / 8, "0");
}

/// Tints the pixels whose first hit is in voxel `v` (the one whose record is shown).
pub fn highlight(c: &mut Canvas, primaries: &[Primary], v: usize) {
    c.map(primaries, 0.45, |p| (p == Primary::Voxel(v)).then_some([255, 0, 255]));
}

/// A record's 16 azimuth x 8 polar bins (as `guide`'s record pictures: black is level 0,
/// viridis 1..15) in the bottom-left corner, under `label`.
pub fn record(c: &mut Canvas, rec: &IrradianceRecord, label: &str) {
    let cell = (c.w / 40).clamp(2, 8);
    let s = text_scale(c.w);
    let (x0, y0) = (2, c.h.saturating_sub(8 * cell + 3));
    c.rect(x0 - 1, y0.saturating_sub(1), 16 * cell + 2, 8 * cell + 2, [255, 255, 255], 1.0);
    for b in 0..record::BIN_COUNT {
        let level = rec.get(b);
        let col = if level == 0 { [0, 0, 0] } else { eval::errormap::viridis(level as f32 / 15.0) };
        c.rect(x0 + (b % 16) * cell, y0 + (b / 16) * cell, cell, cell, col, 1.0);
    }
    c.text(x0 - 1, y0.saturating_sub(8 * s + 4), s, label);
}

/// Font scale: 1 up to 511 pixels wide, then 2.
pub fn text_scale(w: u32) -> u32 {
    if w >= 512 { 2 } else { 1 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxel_index_matches_the_kernel_on_faces_and_outside() {
        let grid = VoxelGrid::new(scene::Aabb::new(Vec3::ZERO, Vec3::splat(4.0)), [4, 4, 4]).unwrap();
        assert_eq!(voxel_index(&grid, Vec3::new(0.5, 1.5, 2.5)), Some(grid.linear_index([0, 1, 2])));
        assert_eq!(voxel_index(&grid, Vec3::new(1.0, 0.0, 0.0)), Some(grid.linear_index([1, 0, 0])));
        assert_eq!(voxel_index(&grid, Vec3::new(4.0, 0.0, 0.0)), None, "the max face is outside");
        assert_eq!(voxel_index(&grid, Vec3::new(-0.1, 0.0, 0.0)), None);
    }

    #[test]
    fn text_draws_white_glyph_pixels_inside_its_box() {
        let mut c = Canvas { w: 40, h: 12, px: vec![100; 40 * 12 * 3] };
        c.text(0, 0, 1, "H1");
        let white = c.px.chunks(3).filter(|p| p == &[255, 255, 255]).count();
        assert!(white > 10, "{white}");
        assert_eq!(&c.px[3 * 39..3 * 40], &[100, 100, 100], "right of the box untouched");
    }
}
