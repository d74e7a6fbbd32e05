//! Power-proportional emitter selection for next-event estimation: Vose's alias table, O(1)
//! per sample on the GPU. Rust twin of `shaders/emitters.wgsl`.

use bytemuck::{Pod, Zeroable};

/// One column of the alias table (WGSL `AliasEntry`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AliasEntry {
    /// Probability of keeping this column's own emitter.
    pub prob: f32,
    pub alias_to: u32,
    /// Reordered (BVH-order) triangle index of this column's emitter.
    pub tri: u32,
    /// Probability that this emitter is picked overall.
    pub pmf: f32,
}

/// Builds the table from non-negative weights (emitter powers); `tris` are their triangles.
/// All-zero weights fall back to uniform, so a scene of black emitters still samples validly.
pub fn alias_table(weights: &[f32], tris: &[u32]) -> Vec<AliasEntry> {
    assert_eq!(weights.len(), tris.len());
    let n = weights.len();
    if n == 0 {
        return Vec::new();
    }
    let w: Vec<f64> =
        weights.iter().map(|&x| if x.is_finite() && x > 0.0 { x as f64 } else { 0.0 }).collect();
    let total: f64 = w.iter().sum();
    let pmf: Vec<f64> =
        if total > 0.0 { w.iter().map(|x| x / total).collect() } else { vec![1.0 / n as f64; n] };
    let mut scaled: Vec<f64> = pmf.iter().map(|p| p * n as f64).collect();
    let mut table: Vec<AliasEntry> = (0..n)
        .map(|i| AliasEntry { prob: 1.0, alias_to: i as u32, tri: tris[i], pmf: pmf[i] as f32 })
        .collect();
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
    while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
        small.pop();
        table[s].prob = scaled[s] as f32;
        table[s].alias_to = l as u32;
        scaled[l] -= 1.0 - scaled[s];
        if scaled[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // Leftovers are 1 up to rounding.
    for i in small.into_iter().chain(large) {
        table[i].prob = 1.0;
        table[i].alias_to = i as u32;
    }
    table
}

/// The WGSL `pick_emitter`: `u.0` chooses the column, `u.1` the coin.
pub fn pick(table: &[AliasEntry], u: (f32, f32)) -> usize {
    let n = table.len();
    let i = ((u.0 * n as f32) as usize).min(n - 1);
    if u.1 < table[i].prob { i } else { table[i].alias_to as usize }
}

/// The exact probability with which [`pick`] returns each column, from the table itself (the
/// chi-square tests compare sampled frequencies against this and against `pmf`).
pub fn pick_probabilities(table: &[AliasEntry]) -> Vec<f64> {
    let n = table.len() as f64;
    let mut p = vec![0.0; table.len()];
    for (i, e) in table.iter().enumerate() {
        p[i] += e.prob as f64 / n;
        p[e.alias_to as usize] += (1.0 - e.prob as f64) / n;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_reproduces_the_pmf() {
        let w = [1.0, 0.0, 3.0, 0.5, 10.0, 2.0, 0.0, 7.5];
        let t = alias_table(&w, &(0..8).collect::<Vec<_>>());
        let total: f32 = w.iter().sum();
        for (p, (wi, e)) in pick_probabilities(&t).iter().zip(w.iter().zip(&t)) {
            assert!((p - (*wi / total) as f64).abs() < 1e-6, "{p} vs {}", wi / total);
            assert!((e.pmf - wi / total).abs() < 1e-6);
        }
    }

    #[test]
    fn degenerate_weights() {
        let t = alias_table(&[0.0, 0.0, f32::NAN], &[5, 6, 7]);
        for p in pick_probabilities(&t) {
            assert!((p - 1.0 / 3.0).abs() < 1e-6);
        }
        assert!(alias_table(&[], &[]).is_empty());
        let one = alias_table(&[2.0], &[9]);
        assert_eq!(pick(&one, (0.999_999_9, 0.999_999_9)), 0);
    }
}
