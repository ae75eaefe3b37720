//! Real polynomials in descending powers of s: products, sums, roots (companion-matrix
//! eigenvalues, the method of numpy's `roots` and MATLAB's `roots`) and the polynomial with given
//! roots. Evaluation at a point is [`crate::tf::polyval`].

use crate::{Complex64, LtiError, linalg};
use nalgebra::DMatrix;

/// Removes leading zero coefficients; the zero polynomial becomes `[0.0]`.
pub fn trim(p: &[f64]) -> Vec<f64> {
    let first = p.iter().position(|c| *c != 0.0).unwrap_or(p.len());
    if first == p.len() { vec![0.0] } else { p[first..].to_vec() }
}

/// Degree of a polynomial (of its trimmed form; 0 for constants and the zero polynomial).
pub fn degree(p: &[f64]) -> usize {
    trim(p).len() - 1
}

/// Product p·q.
pub fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    if p.is_empty() || q.is_empty() {
        return vec![0.0];
    }
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// Sum p + q (aligned at the constant term).
pub fn add(p: &[f64], q: &[f64]) -> Vec<f64> {
    let n = p.len().max(q.len());
    let mut out = vec![0.0; n];
    for (i, a) in p.iter().rev().enumerate() {
        out[n - 1 - i] += a;
    }
    for (i, b) in q.iter().rev().enumerate() {
        out[n - 1 - i] += b;
    }
    out
}

/// c·p.
pub fn scale(p: &[f64], c: f64) -> Vec<f64> {
    p.iter().map(|a| a * c).collect()
}

/// Roots of p, sorted by real part then imaginary part. Zero roots from trailing zero
/// coefficients are exact; the rest are eigenvalues of the companion matrix.
pub fn roots(p: &[f64]) -> Result<Vec<Complex64>, LtiError> {
    let p = trim(p);
    let nz = p.iter().rev().take_while(|c| **c == 0.0).count().min(p.len() - 1);
    let core = &p[..p.len() - nz];
    let n = core.len() - 1;
    let mut out = vec![Complex64::new(0.0, 0.0); nz];
    if n > 0 {
        let mut comp = DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            comp[(0, j)] = -core[j + 1] / core[0];
        }
        for i in 1..n {
            comp[(i, i - 1)] = 1.0;
        }
        out.extend(linalg::eigenvalues(&comp)?);
    }
    linalg::sort_complex(&mut out);
    Ok(out)
}

/// The monic real polynomial with the given roots (complex roots must come in conjugate pairs;
/// the imaginary rounding of the product is dropped).
pub fn from_roots(r: &[Complex64]) -> Vec<f64> {
    let mut c = vec![Complex64::new(1.0, 0.0)];
    for z in r {
        let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
        for (i, a) in c.iter().enumerate() {
            next[i] += a;
            next[i + 1] -= a * z;
        }
        c = next;
    }
    c.into_iter().map(|z| z.re).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roots_of_known_polynomials() {
        let r = roots(&[1.0, -3.0, 2.0]).unwrap();
        assert!((r[0].re - 1.0).abs() < 1e-14 && (r[1].re - 2.0).abs() < 1e-14);
        let r = roots(&[1.0, 0.0, 1.0, 0.0]).unwrap();
        assert_eq!(r.len(), 3);
        assert!(r.iter().any(|z| z.norm() == 0.0));
        assert!(r.iter().any(|z| (z.im - 1.0).abs() < 1e-14));
        let p = from_roots(&r);
        assert!((p[0] - 1.0).abs() < 1e-14 && (p[2] - 1.0).abs() < 1e-14 && p[1].abs() < 1e-14);
    }

    #[test]
    fn mul_and_add() {
        assert_eq!(mul(&[1.0, 1.0], &[1.0, -1.0]), vec![1.0, 0.0, -1.0]);
        assert_eq!(add(&[1.0, 0.0, 0.0], &[2.0, 3.0]), vec![1.0, 2.0, 3.0]);
        assert_eq!(trim(&[0.0, 0.0, 2.0]), vec![2.0]);
    }
}
