//! Filling no-data cells of a grid from their valid surroundings.

use std::collections::VecDeque;

/// Fills every cell with `missing[i] == true` in the row-major `width x height` grid.
///
/// Two passes: an onion-peel fill that gives each missing cell, in order of distance from
/// the valid data, the mean of its already-known 4-neighbours (nearest-valid filling),
/// then `relax_iterations` Gauss-Seidel sweeps of the Laplace equation over the missing
/// cells only, which smooths the fill into a harmonic (diffusion) interpolation while the
/// valid cells stay untouched. Deterministic: cells are visited in a fixed order.
///
/// Returns how many cells were filled, or `None` if there is no valid cell to fill from
/// (then `values` is left unchanged).
pub fn fill_missing(
    values: &mut [f32],
    width: usize,
    height: usize,
    missing: &[bool],
    relax_iterations: usize,
) -> Option<usize> {
    debug_assert_eq!(values.len(), width * height);
    debug_assert_eq!(missing.len(), width * height);
    let to_fill = missing.iter().filter(|&&m| m).count();
    if to_fill == 0 {
        return Some(0);
    }
    if to_fill == missing.len() {
        return None;
    }
    let mut known: Vec<bool> = missing.iter().map(|&m| !m).collect();
    let neighbours = |i: usize| {
        let (c, r) = (i % width, i / width);
        [
            (c > 0).then(|| i - 1),
            (c + 1 < width).then(|| i + 1),
            (r > 0).then(|| i - width),
            (r + 1 < height).then(|| i + width),
        ]
        .into_iter()
        .flatten()
    };

    // Onion peel: layer by layer outward from the valid data.
    let mut layer: Vec<usize> = (0..values.len())
        .filter(|&i| !known[i] && neighbours(i).any(|j| known[j]))
        .collect();
    let mut queued = vec![false; values.len()];
    for &i in &layer {
        queued[i] = true;
    }
    while !layer.is_empty() {
        let fills: Vec<f32> = layer
            .iter()
            .map(|&i| {
                let (sum, n) = neighbours(i)
                    .filter(|&j| known[j])
                    .fold((0.0, 0), |(s, n), j| (s + values[j], n + 1));
                sum / n as f32
            })
            .collect();
        let mut next = VecDeque::new();
        for (&i, v) in layer.iter().zip(fills) {
            values[i] = v;
            known[i] = true;
        }
        for &i in &layer {
            for j in neighbours(i) {
                if !known[j] && !queued[j] {
                    queued[j] = true;
                    next.push_back(j);
                }
            }
        }
        layer = next.into_iter().collect();
    }

    // Relaxation toward the harmonic fill.
    let holes: Vec<usize> = (0..values.len()).filter(|&i| missing[i]).collect();
    for _ in 0..relax_iterations {
        for &i in &holes {
            let (sum, n) = neighbours(i).fold((0.0, 0), |(s, n), j| (s + values[j], n + 1));
            values[i] = sum / n as f32;
        }
    }
    Some(to_fill)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonic_fill_reproduces_a_linear_ramp() {
        // A linear function is harmonic: filling a hole in a ramp must give the ramp back.
        let (w, h) = (20, 12);
        let truth: Vec<f32> = (0..w * h)
            .map(|i| (i % w) as f32 * 0.1 + (i / w) as f32 * 0.05)
            .collect();
        let missing: Vec<bool> = (0..w * h)
            .map(|i| (5..12).contains(&(i % w)) && (3..9).contains(&(i / w)))
            .collect();
        let mut values: Vec<f32> = truth
            .iter()
            .zip(&missing)
            .map(|(&t, &m)| if m { 0.0 } else { t })
            .collect();
        assert_eq!(fill_missing(&mut values, w, h, &missing, 500), Some(42));
        for (v, t) in values.iter().zip(&truth) {
            assert!((v - t).abs() < 1e-3, "{v} vs {t}");
        }
    }

    #[test]
    fn nothing_to_fill_from_is_reported() {
        let mut values = vec![0.0; 4];
        assert_eq!(fill_missing(&mut values, 2, 2, &[true; 4], 10), None);
    }
}
