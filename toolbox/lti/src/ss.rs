//! `Ss`: a state-space model ẋ = A x + B u, y = C x + D u with named states, inputs and outputs.

use crate::LtiError;
use nalgebra::DMatrix;

/// Continuous-time state-space model with signal names.
///
/// Invariants (checked by [`Ss::new`]): A is n×n, B n×m, C p×n, D p×m, all entries finite, one
/// name per state, input and output.
#[derive(Debug, Clone, PartialEq)]
pub struct Ss {
    /// State matrix A (n × n).
    pub a: DMatrix<f64>,
    /// Input matrix B (n × m).
    pub b: DMatrix<f64>,
    /// Output matrix C (p × n).
    pub c: DMatrix<f64>,
    /// Feedthrough matrix D (p × m).
    pub d: DMatrix<f64>,
    /// State names (n).
    pub states: Vec<String>,
    /// Input names (m).
    pub inputs: Vec<String>,
    /// Output names (p).
    pub outputs: Vec<String>,
}

fn default_names(prefix: &str, n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{prefix}{i}")).collect()
}

fn check_finite(field: &str, m: &DMatrix<f64>) -> Result<(), LtiError> {
    match m.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(LtiError::NonFinite { field: field.into(), index }),
        None => Ok(()),
    }
}

fn check_shape(field: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<(), LtiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(LtiError::Dimension {
            field: field.into(),
            expected: format!("{rows} x {cols}"),
            found: format!("{} x {}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

impl Ss {
    /// A state-space model with default names `x0.., u0.., y0..`.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self, LtiError> {
        let n = a.nrows();
        check_shape("a", &a, n, n)?;
        let m = b.ncols();
        check_shape("b", &b, n, m)?;
        let p = c.nrows();
        check_shape("c", &c, p, n)?;
        check_shape("d", &d, p, m)?;
        for (field, mat) in [("a", &a), ("b", &b), ("c", &c), ("d", &d)] {
            check_finite(field, mat)?;
        }
        Ok(Self {
            a,
            b,
            c,
            d,
            states: default_names("x", n),
            inputs: default_names("u", m),
            outputs: default_names("y", p),
        })
    }

    /// The same model with signal names; each list must have one name per signal.
    pub fn with_names(mut self, states: Vec<String>, inputs: Vec<String>, outputs: Vec<String>) -> Result<Self, LtiError> {
        for (field, names, n) in [("states", &states, self.nstates()), ("inputs", &inputs, self.ninputs()), ("outputs", &outputs, self.noutputs())] {
            if names.len() != n {
                return Err(LtiError::Dimension { field: field.into(), expected: format!("{n} names"), found: format!("{}", names.len()) });
            }
        }
        self.states = states;
        self.inputs = inputs;
        self.outputs = outputs;
        Ok(self)
    }

    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs m.
    pub fn ninputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs p.
    pub fn noutputs(&self) -> usize {
        self.c.nrows()
    }

    /// Index of the state, input or output called `name` in `names`.
    pub fn index_of(names: &[String], name: &str) -> Option<usize> {
        names.iter().position(|s| s == name)
    }
}
