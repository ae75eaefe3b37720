//! Frequency grids. Frequencies are in rad/s everywhere inside idtool.

/// `n` points logarithmically spaced from `omega_min` to `omega_max` inclusive (rad/s).
///
/// Returns an empty vector when `n == 0` and `[omega_min]` when `n == 1`.
pub fn log_grid(omega_min: f64, omega_max: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![omega_min],
        _ => {
            let (a, b) = (omega_min.ln(), omega_max.ln());
            (0..n).map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp()).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_grid_spans_the_range() {
        let w = log_grid(0.1, 100.0, 4);
        assert_eq!(w.len(), 4);
        approx::assert_relative_eq!(w[0], 0.1, max_relative = 1e-12);
        approx::assert_relative_eq!(w[1], 1.0, max_relative = 1e-12);
        approx::assert_relative_eq!(w[3], 100.0, max_relative = 1e-12);
    }
}
