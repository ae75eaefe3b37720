//! The crate's dense linear algebra: eigenvalues (through faer), real and complex solves (faer LU
//! with partial pivoting), the Hessenberg form used for frequency evaluation, the matrix
//! exponential and the matrix logarithm.
//!
//! Every faer call of the crate lives in this file, so that a faer upgrade (its API moves between
//! 0.x minors) is a one-file change. Matrices enter and leave as nalgebra `DMatrix<f64>`, the type
//! of [`crate::Ss`]'s fields.

use crate::{Complex64, LtiError};
use faer::linalg::solvers::Solve;
use nalgebra::DMatrix;

fn to_faer(m: &DMatrix<f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn from_faer(m: faer::MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Orders complex numbers by real part, then imaginary part (the order in which poles are
/// reported everywhere in idtool).
pub fn sort_complex(v: &mut [Complex64]) {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
}

/// Eigenvalues of a real square matrix, sorted by real part then imaginary part. Complex pairs
/// are made exactly conjugate (faer returns them to rounding).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex64>, LtiError> {
    if a.nrows() == 0 {
        return Ok(Vec::new());
    }
    let mut ev: Vec<Complex64> = to_faer(a)
        .eigenvalues()
        .map_err(|e| LtiError::Invalid(format!("eigenvalue iteration failed: {e:?}")))?
        .into_iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect();
    // Parts below rounding relative to the matrix are noise: snap them so that a real pole is
    // real, and an integrator sits exactly at the origin rather than at ±1e-17 (which would make
    // `stable` depend on the sign of a rounding error).
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE);
    for z in &mut ev {
        if z.im.abs() <= 1e-14 * scale {
            z.im = 0.0;
        }
        if z.re.abs() <= 1e-14 * scale {
            z.re = 0.0;
        }
    }
    sort_complex(&mut ev);
    Ok(ev)
}

/// Solves the real system A X = B by LU with partial pivoting (A square). Fails when A is
/// singular to working precision.
pub fn solve(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<DMatrix<f64>, LtiError> {
    let n = a.nrows();
    if a.ncols() != n || b.nrows() != n {
        return Err(LtiError::Dimension {
            field: "solve".into(),
            expected: format!("{n} x {n} and {n} rows"),
            found: format!("{} x {} and {} rows", a.nrows(), a.ncols(), b.nrows()),
        });
    }
    if n == 0 {
        return Ok(b.clone());
    }
    let fa = to_faer(a);
    let lu = fa.partial_piv_lu();
    let x = lu.solve(to_faer(b));
    if !reciprocal_condition_ok(a, &from_faer(x.as_ref()), b) {
        return Err(LtiError::Invalid("matrix is singular to working precision".into()));
    }
    Ok(from_faer(x.as_ref()))
}

// A solve is trusted when the solution is finite and its residual is small relative to the data:
// partial-pivoting LU is backward stable, so a large residual means a singular matrix.
fn reciprocal_condition_ok(a: &DMatrix<f64>, x: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    if x.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let r = a * x - b;
    let scale = a.norm() * x.norm() + b.norm();
    r.norm() <= 1e-8 * scale.max(f64::MIN_POSITIVE)
}

/// Upper Hessenberg form A = Q H Qᵀ by Householder reflections (Golub & Van Loan, Alg. 7.4.2).
/// Returns (H, Q) with Q orthogonal. Used once per model so that each frequency of
/// [`HessenbergSolver`] costs O(n²) instead of O(n³).
pub fn hessenberg(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut h = a.clone();
    let mut q = DMatrix::<f64>::identity(n, n);
    for k in 0..n.saturating_sub(2) {
        let alpha_norm = (k + 1..n).map(|i| h[(i, k)] * h[(i, k)]).sum::<f64>().sqrt();
        if alpha_norm == 0.0 {
            continue;
        }
        let x0 = h[(k + 1, k)];
        let alpha = if x0 >= 0.0 { -alpha_norm } else { alpha_norm };
        let mut v: Vec<f64> = (k + 1..n).map(|i| h[(i, k)]).collect();
        v[0] -= alpha;
        let vnorm2: f64 = v.iter().map(|x| x * x).sum();
        if vnorm2 == 0.0 {
            continue;
        }
        // H ← P H P with P = I − 2 v vᵀ / (vᵀv) acting on rows/cols k+1..n.
        for j in 0..n {
            let s: f64 = v.iter().enumerate().map(|(r, vi)| vi * h[(k + 1 + r, j)]).sum::<f64>() * 2.0 / vnorm2;
            for (r, vi) in v.iter().enumerate() {
                h[(k + 1 + r, j)] -= s * vi;
            }
        }
        for i in 0..n {
            let s: f64 = v.iter().enumerate().map(|(r, vi)| vi * h[(i, k + 1 + r)]).sum::<f64>() * 2.0 / vnorm2;
            for (r, vi) in v.iter().enumerate() {
                h[(i, k + 1 + r)] -= s * vi;
            }
            let s: f64 = v.iter().enumerate().map(|(r, vi)| vi * q[(i, k + 1 + r)]).sum::<f64>() * 2.0 / vnorm2;
            for (r, vi) in v.iter().enumerate() {
                q[(i, k + 1 + r)] -= s * vi;
            }
        }
        for i in k + 2..n {
            h[(i, k)] = 0.0;
        }
    }
    (h, q)
}

/// Solves (s I − H) X = R for an upper Hessenberg H and complex s, by Gaussian elimination with
/// partial pivoting between adjacent rows (the only rows with entries below the diagonal), the
/// method of Laub (1981) for frequency response. O(n²) per right-hand side, no inverse formed.
/// Scratch buffers are kept, so repeated calls allocate nothing.
#[derive(Debug, Clone)]
pub struct HessenbergSolver {
    h: DMatrix<f64>,
    n: usize,
    work: Vec<Complex64>,
    // max |h_ij|, for the singularity test (computed once, not per solve).
    h_max: f64,
}

impl HessenbergSolver {
    /// A solver for the upper Hessenberg matrix `h`.
    pub fn new(h: DMatrix<f64>) -> Self {
        let n = h.nrows();
        let h_max = h.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        Self { h, n, work: vec![Complex64::new(0.0, 0.0); n * n], h_max }
    }

    /// Overwrites `rhs` (n × m, column-major) with X solving (s I − H) X = rhs. Returns false when
    /// s is an eigenvalue of H to working precision (a pole on the evaluation point).
    pub fn solve_in_place(&mut self, s: Complex64, rhs: &mut [Complex64], m: usize) -> bool {
        let n = self.n;
        if n == 0 {
            return true;
        }
        // M = s I − H, column-major in `work`; only the Hessenberg band i ≤ j + 1 is ever read.
        let h = self.h.as_slice();
        for j in 0..n {
            for i in 0..(j + 2).min(n) {
                let hij = h[i + j * n];
                self.work[i + j * n] = if i == j { s - hij } else { Complex64::new(-hij, 0.0) };
            }
        }
        let w = &mut self.work;
        let scale = self.h_max.max(s.norm()).max(f64::MIN_POSITIVE);
        for k in 0..n {
            if k + 1 < n && w[k + 1 + k * n].norm_sqr() > w[k + k * n].norm_sqr() {
                for j in k..n {
                    w.swap(k + j * n, k + 1 + j * n);
                }
                for c in 0..m {
                    rhs.swap(k + c * n, k + 1 + c * n);
                }
            }
            let pivot = w[k + k * n];
            if pivot.norm() <= 1e-300 * scale || !pivot.is_finite() {
                return false;
            }
            if k + 1 < n {
                let l = w[k + 1 + k * n] / pivot;
                if l != Complex64::new(0.0, 0.0) {
                    for j in k + 1..n {
                        let t = w[k + j * n];
                        w[k + 1 + j * n] -= l * t;
                    }
                    for c in 0..m {
                        let t = rhs[k + c * n];
                        rhs[k + 1 + c * n] -= l * t;
                    }
                }
            }
        }
        for c in 0..m {
            for i in (0..n).rev() {
                let mut acc = rhs[i + c * n];
                for j in i + 1..n {
                    acc -= w[i + j * n] * rhs[j + c * n];
                }
                rhs[i + c * n] = acc / w[i + i * n];
            }
        }
        rhs.iter().all(|z| z.is_finite())
    }
}

/// Matrix exponential e^A by Padé approximation with scaling and squaring (Higham 2005, the
/// algorithm of MATLAB's `expm` and scipy's `expm`; nalgebra's implementation).
pub fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    if a.nrows() == 0 {
        return a.clone();
    }
    a.exp()
}

/// (e^(A t), ∫₀ᵗ e^(A σ) dσ · B) from one exponential of the augmented matrix [[A, B], [0, 0]]·t
/// (Van Loan 1978): the zero-order-hold state transition and input matrices.
pub fn expm_zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let m = b.ncols();
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * t));
    let e = expm(&aug);
    (e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, m)).into_owned())
}

/// Principal matrix logarithm by inverse scaling and squaring (Higham, *Functions of Matrices*,
/// 2008, §11.5): repeated Denman–Beavers square roots until ‖X − I‖₁ ≤ 0.25, then
/// log(I + E) = ∫₀¹ E (I + tE)⁻¹ dt by 12-point Gauss–Legendre quadrature (the diagonal Padé
/// approximant in partial fractions), scaled back by 2^k. Fails when the matrix has eigenvalues on
/// the closed negative real axis (no real logarithm).
pub fn logm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, LtiError> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let mut x = a.clone();
    let mut k = 0u32;
    while (&x - &id).lp_norm(1) > 0.25 {
        if k > 60 {
            return Err(LtiError::Invalid("matrix logarithm: square roots do not converge (eigenvalue on the negative real axis?)".into()));
        }
        x = sqrtm(&x)?;
        k += 1;
    }
    let e = &x - &id;
    // Gauss–Legendre nodes and weights on [−1, 1], 12 points.
    const NODES: [f64; 6] =
        [0.125_233_408_511_468_9, 0.367_831_498_998_180_2, 0.587_317_954_286_617_4, 0.769_902_674_194_304_7, 0.904_117_256_370_474_9, 0.981_560_634_246_719_3];
    const WEIGHTS: [f64; 6] =
        [0.249_147_045_813_402_8, 0.233_492_536_538_354_8, 0.203_167_426_723_065_9, 0.160_078_328_543_346_2, 0.106_939_325_995_318_4, 0.047_175_336_386_511_8];
    let mut log = DMatrix::<f64>::zeros(n, n);
    for (xi, wi) in NODES.iter().zip(WEIGHTS.iter()) {
        for sgn in [-1.0, 1.0] {
            let t = 0.5 * (1.0 + sgn * xi);
            let m = &id + &e * t;
            log += solve(&m, &e)? * (0.5 * wi);
        }
    }
    Ok(log * 2f64.powi(k as i32))
}

/// Principal square root by the scaled Denman–Beavers iteration (product form avoided for
/// clarity; each step solves two linear systems instead of forming inverses explicitly).
fn sqrtm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, LtiError> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let mut y = a.clone();
    let mut z = id.clone();
    for _ in 0..100 {
        let y_inv = solve(&y, &id)?;
        let z_inv = solve(&z, &id)?;
        let y_next = (&y + z_inv) * 0.5;
        let z_next = (&z + y_inv) * 0.5;
        let change = (&y_next - &y).norm() / y_next.norm().max(f64::MIN_POSITIVE);
        y = y_next;
        z = z_next;
        if change < 1e-15 {
            return Ok(y);
        }
    }
    if y.iter().all(|v| v.is_finite()) { Ok(y) } else { Err(LtiError::Invalid("matrix square root did not converge".into())) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn eigenvalues_sorted_and_conjugate() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -4.0, -0.4, 0.0, 0.0, 0.0, -2.0]);
        let ev = eigenvalues(&a).unwrap();
        assert_relative_eq!(ev[0].re, -2.0, epsilon = 1e-12);
        assert_relative_eq!(ev[1].re, -0.2, epsilon = 1e-12);
        assert_relative_eq!(ev[1].im, -(4.0f64 - 0.04).sqrt(), epsilon = 1e-12);
        assert_relative_eq!(ev[2].im, (4.0f64 - 0.04).sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn hessenberg_is_similar_and_upper_hessenberg() {
        let a = DMatrix::from_fn(6, 6, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i == j { 2.0 } else { 0.0 });
        let (h, q) = hessenberg(&a);
        for i in 0..6usize {
            for j in 0..i.saturating_sub(1) {
                assert_eq!(h[(i, j)], 0.0);
            }
        }
        assert!((&q * &h * q.transpose() - &a).norm() < 1e-12 * a.norm());
        assert!((q.transpose() * &q - DMatrix::<f64>::identity(6, 6)).norm() < 1e-13);
    }

    #[test]
    fn hessenberg_solve_matches_direct() {
        let a = DMatrix::from_fn(5, 5, |i, j| (i as f64 + 1.0) * if j + 1 >= i { 1.0 + j as f64 } else { 0.0 } - if i == j { 9.0 } else { 0.0 });
        let (h, _) = hessenberg(&a);
        let mut solver = HessenbergSolver::new(h.clone());
        let s = Complex64::new(0.3, 2.0);
        let mut x: Vec<Complex64> = (0..5).map(|i| Complex64::new(i as f64, 1.0)).collect();
        let b = x.clone();
        assert!(solver.solve_in_place(s, &mut x, 1));
        for i in 0..5 {
            let mut r = s * x[i];
            for j in 0..5 {
                r -= h[(i, j)] * x[j];
            }
            assert!((r - b[i]).norm() < 1e-12);
        }
    }

    #[test]
    fn log_inverts_exp() {
        let a = DMatrix::from_row_slice(3, 3, &[-0.5, 1.0, 0.0, -2.0, -0.3, 0.4, 0.1, 0.0, -1.2]);
        let l = logm(&expm(&a)).unwrap();
        assert!((l - a).norm() < 1e-12);
    }
}
