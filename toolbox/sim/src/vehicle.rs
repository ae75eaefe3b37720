//! The `Vehicle` interface: ẋ = f(t, x, u), y = h(t, x, u), with named, unit-carrying signals.
//!
//! Vectors are plain slices so that integrators can keep preallocated buffers and hot loops
//! allocate nothing; the vehicle's own code may use nalgebra fixed-size types inside.

/// A named signal with its SI unit, e.g. `Signal::new("p", "rad/s")`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signal {
    /// Name as in the source document (`u`, `theta1s`, `Omega1`, `sigma`, ...).
    pub name: String,
    /// SI unit (`m/s`, `rad`, `rad/s`, `N`, `V`, `A`, `W`, `-` for dimensionless).
    pub unit: String,
}

impl Signal {
    /// A signal called `name` in `unit`.
    pub fn new(name: &str, unit: &str) -> Self {
        Self { name: name.to_string(), unit: unit.to_string() }
    }
}

/// Something that ends the validity of a model and must stop a simulation with a clear message
/// (lift-off of a rolling vehicle, gimbal lock, a state leaving its physical range).
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Short machine-readable kind, e.g. `lift_off`, `gimbal_lock`.
    pub kind: String,
    /// Human-readable description with the numbers that matter.
    pub message: String,
}

/// A nonlinear vehicle model ẋ = f(t, x, u), y = h(t, x, u).
///
/// Units are SI and radians. `derivatives` and `outputs` must not allocate: they are called in the
/// integrator's inner loop.
pub trait Vehicle {
    /// State names and units (defines n = `states().len()`).
    fn states(&self) -> &[Signal];
    /// Input names and units (defines m).
    fn inputs(&self) -> &[Signal];
    /// Output names and units (defines p).
    fn outputs(&self) -> &[Signal];
    /// ẋ = f(t, x, u), written into `xdot` (length n).
    fn derivatives(&self, t: f64, x: &[f64], u: &[f64], xdot: &mut [f64]);
    /// y = h(t, x, u), written into `y` (length p).
    fn output(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]);
    /// An event that ends the model's validity at (t, x, u), if any. Checked after each step.
    fn event(&self, _t: f64, _x: &[f64], _u: &[f64]) -> Option<Event> {
        None
    }
    /// Brings the state back onto its constraint manifold after a step (e.g. renormalises a
    /// quaternion). The default does nothing.
    fn project(&self, _x: &mut [f64]) {}
}
