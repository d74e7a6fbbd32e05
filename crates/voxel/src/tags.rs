//! Per-voxel tag bits. The GPU passes write the same bits into a `u32` per voxel (same layout
//! as [`crate::linear_index`]), so a readback is a [`VoxelTags`] and can be diffed against the
//! CPU oracle.

use std::fmt;

/// X: nothing in the voxel.
pub const EMPTY: u32 = 0;
/// O: some triangle overlaps the voxel.
pub const OCCUPIED: u32 = 1;
/// L: some emissive triangle overlaps the voxel.
pub const EMITTER: u32 = 2;
/// P: directly lit (a reflective-shadow-map texel landed in it).
pub const LIT: u32 = 4;
/// Lit through a dielectric (a refracted shadow-map texel landed in it).
pub const CAUSTIC: u32 = 8;
/// Every defined bit; anything else in a readback is a bug.
pub const ALL: u32 = OCCUPIED | EMITTER | LIT | CAUSTIC;

/// Tag bits as letters, e.g. `"O|L"`, `"X"` for none, unknown bits in hex.
pub fn describe(bits: u32) -> String {
    if bits == EMPTY {
        return "X".into();
    }
    let mut parts: Vec<String> = [(OCCUPIED, "O"), (EMITTER, "L"), (LIT, "P"), (CAUSTIC, "C")]
        .iter()
        .filter(|(f, _)| bits & f != 0)
        .map(|(_, s)| s.to_string())
        .collect();
    if bits & !ALL != 0 {
        parts.push(format!("{:#x}", bits & !ALL));
    }
    parts.join("|")
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VoxelTags {
    pub dims: [u32; 3],
    pub bits: Vec<u32>,
}

/// A buffer whose length does not match its dims (e.g. a truncated GPU readback).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TagLengthError {
    pub dims: [u32; 3],
    pub len: usize,
}

impl fmt::Display for TagLengthError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let want: usize = self.dims.iter().map(|&d| d as usize).product();
        write!(f, "voxel tags for dims {:?} need {want} entries, got {}", self.dims, self.len)
    }
}

impl std::error::Error for TagLengthError {}

impl VoxelTags {
    /// All voxels empty.
    pub fn new(dims: [u32; 3]) -> Self {
        let n = dims.iter().map(|&d| d as usize).product();
        VoxelTags { dims, bits: vec![EMPTY; n] }
    }

    pub fn from_bits(dims: [u32; 3], bits: Vec<u32>) -> Result<Self, TagLengthError> {
        if bits.len() != dims.iter().map(|&d| d as usize).product::<usize>() {
            return Err(TagLengthError { dims, len: bits.len() });
        }
        Ok(VoxelTags { dims, bits })
    }

    pub fn get(&self, c: [u32; 3]) -> u32 {
        self.bits[crate::linear_index(self.dims, c)]
    }

    /// Replaces the voxel's bits.
    pub fn set(&mut self, c: [u32; 3], bits: u32) {
        let i = crate::linear_index(self.dims, c);
        self.bits[i] = bits;
    }

    /// Adds `flags` to the voxel's bits.
    pub fn insert(&mut self, c: [u32; 3], flags: u32) {
        let i = crate::linear_index(self.dims, c);
        self.bits[i] |= flags;
    }

    /// Whether the voxel has every bit of `flags` (`EMPTY`: has no bits at all).
    pub fn has(&self, c: [u32; 3], flags: u32) -> bool {
        matches(self.get(c), flags)
    }

    /// Voxels having every bit of `flag`; `count_with(EMPTY)` counts voxels with no bits.
    pub fn count_with(&self, flag: u32) -> usize {
        self.bits.iter().filter(|&&b| matches(b, flag)).count()
    }

    /// Every voxel with its bits, in linear order.
    pub fn iter(&self) -> impl Iterator<Item = ([u32; 3], u32)> + '_ {
        self.bits.iter().enumerate().map(|(i, &b)| (crate::coords(self.dims, i), b))
    }

    /// Voxels whose bits differ, as `(voxel, self's bits, other's bits)` in linear order.
    /// Panics if the dims differ: that is a set-up bug, not a difference to explain.
    pub fn diff(&self, other: &VoxelTags) -> Vec<([u32; 3], u32, u32)> {
        assert_eq!(self.dims, other.dims, "diffing voxel tags of different dims");
        self.iter().zip(&other.bits).filter(|((_, a), b)| a != *b).map(|((c, a), &b)| (c, a, b)).collect()
    }
}

fn matches(bits: u32, flags: u32) -> bool {
    if flags == EMPTY { bits == EMPTY } else { bits & flags == flags }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_get_count_diff() {
        let mut a = VoxelTags::new([3, 2, 4]);
        assert_eq!(a.bits.len(), 24);
        assert_eq!(a.count_with(EMPTY), 24);
        a.insert([2, 1, 3], OCCUPIED);
        a.insert([2, 1, 3], EMITTER);
        a.insert([0, 1, 0], OCCUPIED | LIT);
        assert_eq!(a.get([2, 1, 3]), OCCUPIED | EMITTER);
        assert_eq!(*a.bits.last().unwrap(), OCCUPIED | EMITTER, "x fastest, z slowest");
        assert_eq!(a.bits[3], OCCUPIED | LIT);
        assert_eq!(a.count_with(OCCUPIED), 2);
        assert_eq!(a.count_with(OCCUPIED | EMITTER), 1);
        assert_eq!(a.count_with(CAUSTIC), 0);
        assert_eq!(a.count_with(EMPTY), 22);
        assert!(a.has([0, 1, 0], LIT) && !a.has([0, 1, 0], EMITTER) && a.has([1, 1, 1], EMPTY));

        let mut b = a.clone();
        assert!(a.diff(&b).is_empty());
        b.set([2, 1, 3], OCCUPIED);
        b.set([1, 0, 2], CAUSTIC);
        assert_eq!(a.diff(&b), vec![([1, 0, 2], EMPTY, CAUSTIC), ([2, 1, 3], OCCUPIED | EMITTER, OCCUPIED)]);
    }

    #[test]
    fn from_bits_checks_length() {
        assert!(VoxelTags::from_bits([2, 2, 2], vec![0; 8]).is_ok());
        let e = VoxelTags::from_bits([2, 2, 2], vec![0; 7]).unwrap_err();
        assert_eq!(e.to_string(), "voxel tags for dims [2, 2, 2] need 8 entries, got 7");
    }

    #[test]
    fn describe_names_bits() {
        assert_eq!(describe(EMPTY), "X");
        assert_eq!(describe(OCCUPIED | EMITTER), "O|L");
        assert_eq!(describe(ALL), "O|L|P|C");
        assert_eq!(describe(LIT | 0x30), "P|0x30");
    }
}
