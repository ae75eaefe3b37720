//! The blocks of a diagram (python-control `interconnect` systems): each is a rational
//! state-space model whose inputs and outputs are named by the signals they read and write, with
//! per-channel delays, plus the data the linear model leaves out (an actuator's rate and position
//! limits, used by nonlinear simulation and OLOP).

use super::DiagramError;
use crate::{LtiError, Ss, Tf};
use nalgebra::DMatrix;

/// PID in parallel form with a filtered derivative:
/// C(s) = k_p + k_i/s + k_d·N·s/(s + N) (N in rad/s: the derivative acts up to about N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Proportional gain (output unit per input unit).
    pub kp: f64,
    /// Integral gain (per s).
    pub ki: f64,
    /// Derivative gain (s).
    pub kd: f64,
    /// Derivative filter bandwidth N (rad/s, > 0 when `kd` ≠ 0).
    pub n_rad_s: f64,
}

impl Pid {
    /// The transfer function (k_d N + k_p) s² + (k_p N + k_i) s + k_i N over s (s + N), with the
    /// integrator and the filter dropped when their gains are zero.
    pub fn tf(&self) -> Result<Tf, LtiError> {
        let Pid { kp, ki, kd, n_rad_s: n } = *self;
        for (field, v) in [("kp", kp), ("ki", ki), ("kd", kd), ("n_rad_s", n)] {
            if !v.is_finite() {
                return Err(LtiError::Invalid(format!("{field}: expected a finite number, found {v}")));
            }
        }
        if kd != 0.0 && n <= 0.0 {
            return Err(LtiError::Invalid(format!("n_rad_s: the derivative filter needs N > 0 rad/s, found {n}")));
        }
        let p = Tf::gain(kp)?;
        let i = Tf::new(vec![ki], vec![1.0, 0.0])?;
        let d = Tf::new(vec![kd * n, 0.0], vec![1.0, n])?;
        let mut c = p;
        if ki != 0.0 {
            c = c.parallel(&i)?;
        }
        if kd != 0.0 {
            c = c.parallel(&d)?;
        }
        Ok(c)
    }
}

/// Second-order actuator ωₙ²/(s² + 2ζωₙ s + ωₙ²) (its linear model), with the rate and position
/// limits of the real device as data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SecondOrderActuator {
    /// Natural frequency ωₙ (rad/s).
    pub omega_n: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
    /// Rate limit (output unit per s, > 0); `None`: not limited.
    pub rate_limit: Option<f64>,
    /// Position limits (min, max) in the output's unit; `None`: not limited.
    pub position_limits: Option<(f64, f64)>,
}

impl SecondOrderActuator {
    /// The linear (unlimited) model as a state-space system with states position and rate.
    pub fn ss(&self) -> Result<Ss, LtiError> {
        let (w, z) = (self.omega_n, self.zeta);
        if !(w.is_finite() && w > 0.0) {
            return Err(LtiError::Invalid(format!("omega_n_rad_s: expected a positive frequency, found {w}")));
        }
        if !(z.is_finite() && z > 0.0) {
            return Err(LtiError::Invalid(format!("zeta: expected a positive damping ratio, found {z}")));
        }
        if let Some(r) = self.rate_limit
            && !(r.is_finite() && r > 0.0)
        {
            return Err(LtiError::Invalid(format!("rate_limit: expected a positive rate, found {r}")));
        }
        if let Some((lo, hi)) = self.position_limits
            && !(lo.is_finite() && hi.is_finite() && lo < hi)
        {
            return Err(LtiError::Invalid(format!("position_limits: expected [min, max] with min < max, found [{lo}, {hi}]")));
        }
        // ẋ₁ = x₂, ẋ₂ = ωₙ²(u − x₁) − 2ζωₙ x₂, y = x₁: the states are the physical position and
        // rate, which the rate limiter acts on.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, w * w]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        Ss::new(a, b, c, DMatrix::zeros(1, 1))
    }
}

/// What a block is (the linear model is in [`Block::ss`]; this keeps the parameters a person
/// wrote, and the limits).
#[derive(Debug, Clone, PartialEq)]
pub enum BlockKind {
    /// A transfer function.
    Tf(Tf),
    /// A state-space model given inline.
    Ss,
    /// A static gain matrix (mixers, sign changes, unit conversions).
    Gain,
    /// A summing junction with one sign per input.
    Sum(Vec<f64>),
    /// A pure delay (s).
    Delay(f64),
    /// A PID with derivative filter.
    Pid(Pid),
    /// A lead-lag k (s/ω_z + 1)/(s/ω_p + 1).
    LeadLag {
        /// Static gain k.
        gain: f64,
        /// Zero frequency ω_z (rad/s).
        zero_rad_s: f64,
        /// Pole frequency ω_p (rad/s).
        pole_rad_s: f64,
    },
    /// A second-order actuator with limits.
    Actuator(SecondOrderActuator),
    /// A discrete transfer function run at its sample period ([`crate::discrete`]).
    Discrete(crate::discrete::DiscreteTf),
    /// A zero-order hold of sample period T (s) ([`crate::discrete::zoh_response`]).
    Zoh(f64),
    /// A plant from outside the file (a vehicle model linearised at a trim, an identified or
    /// linearised model in JSON); the text says where it came from.
    Plant(String),
}

/// One block: a name, what it is, and its linear model whose input and output names are the
/// signals it reads and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// Block name (unique in the diagram).
    pub name: String,
    /// Kind and parameters.
    pub kind: BlockKind,
    /// The linear model: inputs and outputs named by signal, units and delays attached.
    pub ss: Ss,
}

fn named(ss: Ss, block: &str, inputs: &[&str], outputs: &[&str]) -> Result<Ss, LtiError> {
    let states = (0..ss.nstates()).map(|k| format!("{block}.x{}", k + 1)).collect();
    ss.with_names(states, inputs.iter().map(|s| s.to_string()).collect(), outputs.iter().map(|s| s.to_string()).collect())
}

fn wrap(block: &str, r: Result<Ss, LtiError>) -> Result<Ss, DiagramError> {
    r.map_err(|e| DiagramError::block(block, super::ErrorKind::Invalid, e.to_string()))
}

impl Block {
    /// A SISO transfer function from `input` to `output`; its delay becomes the block's input
    /// delay.
    pub fn tf(name: &str, input: &str, output: &str, tf: &Tf) -> Result<Self, DiagramError> {
        let ss =
            wrap(name, tf.without_delay().to_ss().and_then(|s| named(s, name, &[input], &[output])).and_then(|s| s.with_input_delays(vec![tf.delay_s()])))?;
        Ok(Self { name: name.into(), kind: BlockKind::Tf(tf.clone()), ss })
    }

    /// A state-space block: `ss`'s input and output names are the signals it reads and writes;
    /// its states are renamed `<block>.<state>`.
    pub fn ss(name: &str, ss: Ss) -> Result<Self, DiagramError> {
        Self::plant_like(name, BlockKind::Ss, ss)
    }

    /// A plant from outside the file (see [`BlockKind::Plant`]).
    pub fn plant(name: &str, source: &str, ss: Ss) -> Result<Self, DiagramError> {
        Self::plant_like(name, BlockKind::Plant(source.into()), ss)
    }

    fn plant_like(name: &str, kind: BlockKind, mut ss: Ss) -> Result<Self, DiagramError> {
        ss.states = ss.states.iter().map(|s| format!("{name}.{s}")).collect();
        Ok(Self { name: name.into(), kind, ss })
    }

    /// A static gain: outputs = `matrix` · inputs (rows: outputs).
    pub fn gain(name: &str, inputs: &[&str], outputs: &[&str], matrix: DMatrix<f64>) -> Result<Self, DiagramError> {
        if matrix.shape() != (outputs.len(), inputs.len()) {
            return Err(DiagramError::block(
                name,
                super::ErrorKind::Invalid,
                format!("matrix: expected {} x {} (outputs x inputs), found {} x {}", outputs.len(), inputs.len(), matrix.nrows(), matrix.ncols()),
            ));
        }
        let ss = wrap(name, Ss::gain(matrix).and_then(|s| named(s, name, inputs, outputs)))?;
        Ok(Self { name: name.into(), kind: BlockKind::Gain, ss })
    }

    /// A summing junction: output = Σ signs[k]·inputs[k].
    pub fn sum(name: &str, inputs: &[&str], signs: &[f64], output: &str) -> Result<Self, DiagramError> {
        if signs.len() != inputs.len() {
            return Err(DiagramError::block(
                name,
                super::ErrorKind::Invalid,
                format!("signs: expected {} signs (one per input), found {}", inputs.len(), signs.len()),
            ));
        }
        let mut b = Self::gain(name, inputs, &[output], DMatrix::from_row_slice(1, signs.len(), signs))?;
        b.kind = BlockKind::Sum(signs.to_vec());
        Ok(b)
    }

    /// A pure delay: output(t) = input(t − delay_s).
    pub fn delay(name: &str, input: &str, output: &str, delay_s: f64) -> Result<Self, DiagramError> {
        let ss = wrap(
            name,
            Ss::gain(DMatrix::from_element(1, 1, 1.0)).and_then(|s| named(s, name, &[input], &[output])).and_then(|s| s.with_input_delays(vec![delay_s])),
        )?;
        Ok(Self { name: name.into(), kind: BlockKind::Delay(delay_s), ss })
    }

    /// A PID with derivative filter.
    pub fn pid(name: &str, input: &str, output: &str, pid: Pid) -> Result<Self, DiagramError> {
        let ss = wrap(name, pid.tf().and_then(|t| t.to_ss()).and_then(|s| named(s, name, &[input], &[output])))?;
        Ok(Self { name: name.into(), kind: BlockKind::Pid(pid), ss })
    }

    /// A lead-lag k (s/ω_z + 1)/(s/ω_p + 1).
    pub fn lead_lag(name: &str, input: &str, output: &str, gain: f64, zero_rad_s: f64, pole_rad_s: f64) -> Result<Self, DiagramError> {
        for (field, v) in [("zero_rad_s", zero_rad_s), ("pole_rad_s", pole_rad_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(DiagramError::block(name, super::ErrorKind::Invalid, format!("{field}: expected a positive frequency, found {v}")));
            }
        }
        let tf = Tf::new(vec![gain / zero_rad_s, gain], vec![1.0 / pole_rad_s, 1.0]);
        let ss = wrap(name, tf.and_then(|t| t.to_ss()).and_then(|s| named(s, name, &[input], &[output])))?;
        Ok(Self { name: name.into(), kind: BlockKind::LeadLag { gain, zero_rad_s, pole_rad_s }, ss })
    }

    /// A second-order actuator (its linear model is unlimited; the limits stay on the block).
    pub fn actuator(name: &str, input: &str, output: &str, act: SecondOrderActuator) -> Result<Self, DiagramError> {
        let ss = wrap(name, act.ss().and_then(|s| named(s, name, &[input], &[output])))?;
        let mut ss = ss;
        ss.states = vec![format!("{name}.position"), format!("{name}.rate")];
        Ok(Self { name: name.into(), kind: BlockKind::Actuator(act), ss })
    }

    /// The same block with the unit of every input and output signal (states keep theirs).
    pub fn with_signal_units(mut self, inputs: Vec<String>, outputs: Vec<String>) -> Result<Self, DiagramError> {
        let states = self.ss.state_units.clone();
        self.ss = wrap(&self.name, self.ss.clone().with_units(states, inputs, outputs))?;
        Ok(self)
    }
}
