//! Spectral windows used by the frequency-response estimators.

/// Hann (raised-cosine) window of length `n`, symmetric: `w[k] = 0.5 − 0.5 cos(2πk/(n−1))`.
///
/// The symmetric form is what CIFER and MATLAB's `hann` use for Welch averaging of short records.
pub fn hann(n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![1.0; n];
    }
    let m = (n - 1) as f64;
    (0..n).map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / m).cos()).collect()
}
