//! The specs re-graded on the exported form: both diagrams graded against one spec set, the
//! rows compared one by one (value, Level), the rows that lose Level 1 named, and the lowest loop
//! rate that keeps every spec in Level 1.

use crate::error::{ExportError, numeric};
use idtool_lti::diagram::Diagram;
use idtool_lti::{Complex64, Frd};
use idtool_specs::{ClosedLoopView, Library, Options, Outcome, PilotLoop, SpecError, SpecSet};
use nalgebra::DMatrix;
use serde::Serialize;

/// A diagram as the specs see it, its poles restricted to the modes the disturbance inputs
/// reach (PBH test): command models, the heading model's integrator and a hold's integrator
/// (cancelled by its (1 − e^(−sT)) zero) lie outside every loop and are not eigenvalues of the
/// feedback system. The same rule as `idtool tune`'s view, so both grade alike.
pub struct FeedbackView<'a> {
    /// The diagram.
    pub diagram: &'a Diagram,
}

impl FeedbackView<'_> {
    /// The feedback system's poles (rad/s).
    pub fn feedback_poles(&self) -> Result<Vec<Complex64>, SpecError> {
        let d = self.diagram;
        let inputs: Vec<&str> = d.external_inputs().iter().filter(|e| e.adds_to.is_some()).map(|e| e.name.as_str()).collect();
        let outputs: Vec<&str> = d.outputs().iter().map(String::as_str).collect();
        let ss = d.closed_loop_ss(&inputs, &outputs, idtool_specs::view::DIAGRAM_PADE_ORDER).map_err(|e| SpecError::View(e.to_string()))?;
        let poles = ss.poles().map_err(|e| SpecError::View(e.to_string()))?;
        let n = ss.nstates();
        // One-sample delays in Padé form put entries of order 1/T³ into A: balance it (a
        // similarity, so poles and controllability are unchanged) before the rank test, or a
        // tolerance relative to ‖A‖ would call slow controllable modes uncontrollable.
        let (a, b) = balance(ss.a.clone(), ss.b.clone());
        // PBH by duality: mode λ is uncontrollable iff the eigenvector v of Aᵀ for λ has Bᵀv = 0.
        // Aᵀ is brought to Hessenberg form once; each eigenvector is then two steps of inverse
        // iteration at O(n²), so the test costs O(n³) in all, not an SVD per pole.
        let (h, q) = idtool_lti::linalg::hessenberg(&a.transpose());
        let mut solver = idtool_lti::linalg::HessenbergSolver::new(h);
        let b_norm = b.norm().max(f64::MIN_POSITIVE);
        let mut y = vec![Complex64::new(0.0, 0.0); n];
        Ok(poles
            .into_iter()
            .filter(|&lambda| {
                if lambda.re > -1e-3 {
                    // On or near the axis (integrators, holds): the one test that decides
                    // stability, so the full rank test, on the balanced pair.
                    return pbh_svd(&a, &b, lambda);
                }
                let shift = lambda + Complex64::new(1.0, 1.0) * 1e-9 * (1.0 + lambda.norm());
                y.iter_mut().enumerate().for_each(|(k, v)| *v = Complex64::new(1.0 + 0.1 * k as f64, 0.0));
                for _ in 0..3 {
                    if !solver.solve_in_place(shift, &mut y, 1) {
                        return true;
                    }
                    let norm = y.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
                    if !(norm.is_finite() && norm > 0.0) {
                        return true;
                    }
                    y.iter_mut().for_each(|v| *v /= norm);
                }
                let v: Vec<Complex64> = (0..n).map(|i| (0..n).map(|k| y[k] * q[(i, k)]).sum()).collect();
                let bv: f64 = (0..b.ncols()).map(|j| (0..n).map(|i| v[i] * b[(i, j)]).sum::<Complex64>().norm_sqr()).sum::<f64>().sqrt();
                bv > 1e-8 * b_norm
            })
            .collect())
    }
}

// Whether mode λ is controllable: the smallest singular value of [A − λI, B] above 1e-9·scale.
fn pbh_svd(a: &DMatrix<f64>, b: &DMatrix<f64>, lambda: Complex64) -> bool {
    let n = a.nrows();
    let scale = a.norm().max(b.norm()).max(1.0);
    let mut m = DMatrix::<Complex64>::zeros(n, n + b.ncols());
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = Complex64::new(a[(i, j)], 0.0) - if i == j { lambda } else { Complex64::new(0.0, 0.0) };
        }
        for j in 0..b.ncols() {
            m[(i, n + j)] = Complex64::new(b[(i, j)], 0.0);
        }
    }
    m.singular_values().min() > 1e-9 * scale
}

/// Osborne's diagonal balancing of A (rows and columns of equal norm, by powers of 2), with
/// B's rows scaled alike.
fn balance(mut a: DMatrix<f64>, mut b: DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    for _ in 0..20 {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|j| *j != i).map(|j| a[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|j| *j != i).map(|j| a[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let f = 2f64.powi(((r / c).log2() / 2.0).round() as i32);
            if f != 1.0 {
                changed = true;
                for j in 0..n {
                    a[(j, i)] *= f;
                    a[(i, j)] /= f;
                }
                for j in 0..b.ncols() {
                    b[(i, j)] /= f;
                }
            }
        }
        if !changed {
            break;
        }
    }
    (a, b)
}

impl ClosedLoopView for FeedbackView<'_> {
    fn has_signal(&self, name: &str) -> bool {
        self.diagram.has_signal(name)
    }
    fn broken_loop(&self, at: &str, pilot: Option<&PilotLoop>, omega: &[f64]) -> Result<Frd, SpecError> {
        self.diagram.broken_loop(at, pilot, omega)
    }
    fn closed_loop(&self, from: &str, to: &str, pilot: Option<&PilotLoop>, omega: &[f64]) -> Result<Frd, SpecError> {
        self.diagram.closed_loop(from, to, pilot, omega)
    }
    fn poles(&self) -> Result<Vec<Complex64>, SpecError> {
        self.feedback_poles()
    }
    fn rate_limit(&self, actuator: &str) -> Option<f64> {
        self.diagram.rate_limit(actuator)
    }
    // The batch path: every grid response of the set from one closed-loop solve per frequency.
    fn closed_loop_batch(&self, sources: &[&str], signals: &[&str], omega: &[f64]) -> Option<Result<idtool_lti::MimoFrd, SpecError>> {
        self.diagram.closed_loop_batch(sources, signals, omega)
    }
    fn is_produced(&self, signal: &str) -> bool {
        self.diagram.is_produced(signal)
    }
}

/// Grades `d` against `set`.
pub fn grade(d: &Diagram, library: &Library, set: &SpecSet) -> Result<Vec<Outcome>, ExportError> {
    set.grade(library, &FeedbackView { diagram: d }, Options { margin: 0.0 }).map_err(numeric)
}

/// One spec row: the reference (continuous design) beside the exported form.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Spec name.
    pub spec: String,
    /// Binding label.
    pub label: String,
    /// Worst point's x value, reference and exported.
    pub x_reference: f64,
    /// Exported form's x.
    pub x_exported: f64,
    /// Worst point's y value (2-D charts).
    pub y_reference: Option<f64>,
    /// Exported form's y.
    pub y_exported: Option<f64>,
    /// Level of the reference.
    pub level_reference: u8,
    /// Level of the exported form.
    pub level_exported: u8,
    /// Relative change of x, (exported − reference)/|reference|.
    pub x_change: f64,
}

impl Row {
    /// Whether this row was Level 1 and is not any more.
    pub fn lost_level1(&self) -> bool {
        self.level_reference == 1 && self.level_exported > 1
    }
}

/// The rows of two gradings of the same set.
pub fn compare(reference: &[Outcome], exported: &[Outcome]) -> Vec<Row> {
    reference
        .iter()
        .zip(exported)
        .map(|(r, e)| {
            let (pr, pe) = (&r.points[r.worst], &e.points[e.worst]);
            Row {
                spec: r.spec.clone(),
                label: r.label.clone(),
                x_reference: pr.x,
                x_exported: pe.x,
                y_reference: pr.y,
                y_exported: pe.y,
                level_reference: r.level,
                level_exported: e.level,
                x_change: if pr.x != 0.0 { (pe.x - pr.x) / pr.x.abs() } else { pe.x - pr.x },
            }
        })
        .collect()
}

/// Whether every row of a grading is Level 1.
pub fn all_level1(outcomes: &[Outcome]) -> bool {
    outcomes.iter().all(|o| o.level == 1)
}

/// The lowest loop rate in [lo, hi] Hz at which `level1(rate)` holds, by bisection to `tol_hz`
/// (Level 1 is taken to hold at every rate above one where it holds). `None` when it fails at
/// `hi`. `level1` returns an error for a rate it rejects (below twice the crossover): that
/// counts as failing.
pub fn min_rate(lo: f64, hi: f64, tol_hz: f64, mut level1: impl FnMut(f64) -> Result<bool, ExportError>) -> Result<Option<f64>, ExportError> {
    let mut ok = |r: f64| -> Result<bool, ExportError> {
        match level1(r) {
            Ok(b) => Ok(b),
            Err(ExportError::Input { .. }) => Ok(false),
            Err(e) => Err(e),
        }
    };
    if !ok(hi)? {
        return Ok(None);
    }
    if ok(lo)? {
        return Ok(Some(lo));
    }
    let (mut a, mut b) = (lo, hi);
    while b - a > tol_hz {
        let m = 0.5 * (a + b);
        if ok(m)? { b = m } else { a = m }
    }
    Ok(Some(b))
}
