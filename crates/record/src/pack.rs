//! The packed record: 128 levels of 4 bits in 16 `u32` words, 64 bytes per
//! voxel (the poster's layout).
//!
//! Bin `b` lives in word `b / 8` at bits `4 * (b % 8) .. 4 * (b % 8) + 4`, so
//! word `w` holds polar row `w / 2`, sectors `8 * (w % 2) .. 8 * (w % 2) + 8`
//! (see [`crate::bins`] for the bin numbering). The WGSL twin is
//! `struct IrradianceRecord { words: array<vec4u, 4> }` in
//! `shaders/record.wgsl`: the same 64 bytes (word `w` is
//! `words[w / 4][w % 4]`), laid out identically in storage and uniform
//! buffers (an `array<u32, 16>` would need a 16-byte stride in a uniform
//! buffer).

use bytemuck::{Pod, Zeroable};

use crate::bins::BIN_COUNT;

/// Highest level of a bin (4 bits).
pub const MAX_LEVEL: u8 = 15;
/// `u32` words per record.
pub const RECORD_WORDS: usize = 16;
/// Bytes per record (the GPU array stride).
pub const RECORD_BYTES: usize = 64;

/// Word index of bin `b`.
#[inline]
pub const fn word_of(bin: u32) -> usize {
    (bin / 8) as usize
}

/// Bit offset of bin `b` inside its word.
#[inline]
pub const fn shift_of(bin: u32) -> u32 {
    4 * (bin % 8)
}

/// One voxel's irradiance record: a 4-bit level per direction bin.
/// All-zero is the empty record (no guiding: the tracer uses alpha = 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Pod, Zeroable)]
pub struct IrradianceRecord {
    pub words: [u32; RECORD_WORDS],
}

const _: () = assert!(std::mem::size_of::<IrradianceRecord>() == RECORD_BYTES);

impl IrradianceRecord {
    /// The empty record.
    pub const EMPTY: Self = Self { words: [0; RECORD_WORDS] };

    /// Level (0..=15) of `bin` (0..128; wraps modulo 128 like WGSL, never panics).
    #[inline]
    pub fn get(&self, bin: u32) -> u8 {
        let bin = bin % BIN_COUNT;
        ((self.words[word_of(bin)] >> shift_of(bin)) & 0xF) as u8
    }

    /// Sets `bin`'s level; levels above 15 saturate to 15.
    #[inline]
    pub fn set(&mut self, bin: u32, level: u8) {
        let bin = bin % BIN_COUNT;
        let level = level.min(MAX_LEVEL) as u32;
        let (w, s) = (word_of(bin), shift_of(bin));
        self.words[w] = (self.words[w] & !(0xF << s)) | (level << s);
    }

    /// Packs 128 levels (each saturated to 15).
    pub fn from_levels(levels: &[u8; BIN_COUNT as usize]) -> Self {
        let mut r = Self::EMPTY;
        for (b, &l) in levels.iter().enumerate() {
            r.set(b as u32, l);
        }
        r
    }

    /// The 128 levels, bin order.
    pub fn levels(&self) -> [u8; BIN_COUNT as usize] {
        std::array::from_fn(|b| self.get(b as u32))
    }

    /// True when every level is 0.
    pub fn is_empty(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// A record with every bin at `level`.
    pub fn filled(level: u8) -> Self {
        Self::from_levels(&[level; BIN_COUNT as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_of_bins_in_words() {
        let mut r = IrradianceRecord::EMPTY;
        r.set(0, 1);
        r.set(7, 0xF);
        r.set(8, 3);
        r.set(127, 9);
        assert_eq!(r.words[0], 0xF000_0001);
        assert_eq!(r.words[1], 3);
        assert_eq!(r.words[15], 0x9000_0000);
        assert_eq!(r.get(7), 15);
        r.set(7, 200);
        assert_eq!(r.get(7), 15, "saturates");
        r.set(7, 0);
        assert_eq!(r.words[0], 1);
    }

    #[test]
    fn round_trip_every_level_everywhere() {
        let levels: [u8; 128] = std::array::from_fn(|b| ((b * 7 + b / 16) % 16) as u8);
        let r = IrradianceRecord::from_levels(&levels);
        assert_eq!(r.levels(), levels);
        for b in 0..128u32 {
            for l in 0..16u8 {
                let mut s = r;
                s.set(b, l);
                let mut expect = levels;
                expect[b as usize] = l;
                assert_eq!(s.levels(), expect);
            }
        }
        assert!(IrradianceRecord::EMPTY.is_empty());
        assert!(!IrradianceRecord::filled(1).is_empty());
        assert_eq!(IrradianceRecord::filled(15).words, [u32::MAX; 16]);
        assert_eq!(bytemuck::bytes_of(&r).len(), 64);
    }
}
