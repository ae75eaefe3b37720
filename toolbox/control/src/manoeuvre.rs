//! Design manoeuvres flown with a controller on the nonlinear eVTOL, and what they ask of the
//! drive system: the manoeuvre file (`models/manoeuvres/*.toml`), its command schedule, and per
//! run and per motor the current, voltage, torque, speed, electrical and shaft power, their
//! peaks and times, the axis that sets each peak and the energy balance.
//!
//! A manoeuvre file is a list of `[[manoeuvre]]` tables:
//!
//! ```toml
//! [[manoeuvre]]
//! name = "roll-doublet"             # used in file names and tables
//! description = "10 deg roll-attitude doublet (paper Fig. 7)"
//! channel = "phi_cmd"               # phi_cmd theta_cmd r_cmd w_cmd (pilot), d_phi d_theta d_psi d_w (disturbance)
//! shape = "doublet"                 # step | doublet | ramp
//! amplitude = { value = 10.0, unit = "deg" }   # deg, rad (attitude); deg/s, rad/s (rate); m/s, ft/s (velocity)
//! start_s = 1.0                     # s, when the input starts
//! width_s = 1.0                     # s, doublet: length of each half; ramp: rise time; step: not given
//! duration_s = 8.0                  # s, length of the run
//! ```
//!
//! Velocities are body-axis: a climb is a negative `w_cmd`. Amplitudes are perturbations from
//! hover trim.

use crate::emf_flight::COMMANDS;
use idtool_signal::TimeSeries;
use idtool_sizing::{EnergyBalance, MotorPeaks, MotorRecord, Peak, energy_balance, peak, peaks};
use serde::{Deserialize, Serialize};

/// Input shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Held from `start_s` on.
    Step,
    /// +A for `width_s`, then −A for `width_s`, then 0.
    Doublet,
    /// Linear from 0 at `start_s` to A at `start_s + width_s`, then held.
    Ramp,
}

/// A value with its unit, as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Amplitude {
    /// The number.
    pub value: f64,
    /// Its unit.
    pub unit: String,
}

/// One `[[manoeuvre]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manoeuvre {
    /// Name (letters, digits, `-`, `_`).
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// Command channel of the controller.
    pub channel: String,
    /// Input shape.
    pub shape: Shape,
    /// Amplitude with its unit.
    pub amplitude: Amplitude,
    /// Start of the input (s).
    pub start_s: f64,
    /// Doublet half length or ramp rise time (s).
    pub width_s: Option<f64>,
    /// Run length (s).
    pub duration_s: f64,
}

/// A manoeuvre file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManoeuvreFile {
    /// The manoeuvres, flown in order.
    pub manoeuvre: Vec<Manoeuvre>,
}

/// A bad manoeuvre file: the field and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ManoeuvreError {
    /// Syntax or schema error (the TOML reader's message, with line).
    #[error("{0}")]
    Syntax(String),
    /// A field with a wrong value.
    #[error("manoeuvre[{index}].{field}: {message}")]
    Field {
        /// Position in the file (from 0).
        index: usize,
        /// Field name.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Records missing from a run log.
    #[error("{0}")]
    Log(String),
}

/// The control axis a channel belongs to.
pub fn axis_of(channel: &str) -> &'static str {
    match channel {
        "phi_cmd" | "d_phi" => "roll",
        "theta_cmd" | "d_theta" => "pitch",
        "r_cmd" | "d_psi" => "yaw",
        _ => "heave",
    }
}

/// SI factor of `unit` for a channel whose SI unit is `si`, or `None` when they do not match.
fn factor(unit: &str, si: &str) -> Option<f64> {
    let deg = std::f64::consts::PI / 180.0;
    match (si, unit) {
        ("rad", "rad") | ("rad/s", "rad/s") | ("m/s", "m/s") => Some(1.0),
        ("rad", "deg") | ("rad/s", "deg/s") => Some(deg),
        ("m/s", "ft/s") => Some(0.3048),
        _ => None,
    }
}

impl ManoeuvreFile {
    /// Reads and checks a manoeuvre file's text.
    pub fn from_toml_str(text: &str) -> Result<Self, ManoeuvreError> {
        let file: ManoeuvreFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
            let msg = e.message().replace('\n', " ");
            ManoeuvreError::Syntax(match line {
                Some(l) => format!("line {l}: {msg}"),
                None => msg,
            })
        })?;
        if file.manoeuvre.is_empty() {
            return Err(ManoeuvreError::Syntax("expected at least one [[manoeuvre]]".into()));
        }
        for (i, m) in file.manoeuvre.iter().enumerate() {
            m.check(i)?;
            if file.manoeuvre[..i].iter().any(|o| o.name == m.name) {
                return Err(ManoeuvreError::Field { index: i, field: "name".into(), message: format!("\"{}\" is used twice", m.name) });
            }
        }
        Ok(file)
    }
}

impl Manoeuvre {
    fn check(&self, index: usize) -> Result<(), ManoeuvreError> {
        let bad = |field: &str, message: String| ManoeuvreError::Field { index, field: field.into(), message };
        if self.name.is_empty() || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(bad("name", format!("expected letters, digits, '-' or '_', found \"{}\"", self.name)));
        }
        let Some((_, si)) = COMMANDS.iter().find(|(n, _)| *n == self.channel) else {
            let names: Vec<&str> = COMMANDS.iter().map(|(n, _)| *n).collect();
            return Err(bad("channel", format!("the controller has no channel \"{}\" (it has {})", self.channel, names.join(", "))));
        };
        if factor(&self.amplitude.unit, si).is_none() {
            return Err(bad("amplitude.unit", format!("\"{}\" is not a unit of {} (SI {si})", self.amplitude.unit, self.channel)));
        }
        if !self.amplitude.value.is_finite() {
            return Err(bad("amplitude.value", "expected a finite number".into()));
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 600.0) {
            return Err(bad("duration_s", format!("expected a length in (0, 600] s, found {}", self.duration_s)));
        }
        if !(self.start_s.is_finite() && self.start_s >= 0.0 && self.start_s < self.duration_s) {
            return Err(bad("start_s", format!("expected a start in [0, duration_s) s, found {}", self.start_s)));
        }
        match (self.shape, self.width_s) {
            (Shape::Step, Some(_)) => return Err(bad("width_s", "a step has no width".into())),
            (Shape::Doublet | Shape::Ramp, None) => return Err(bad("width_s", "a doublet or ramp needs width_s (s)".into())),
            (_, Some(w)) if !(w.is_finite() && w > 0.0) => return Err(bad("width_s", format!("expected a width > 0 s, found {w}"))),
            (Shape::Doublet, Some(w)) if self.start_s + 2.0 * w > self.duration_s => {
                return Err(bad("width_s", format!("the doublet ends at {} s, after duration_s = {} s", self.start_s + 2.0 * w, self.duration_s)));
            }
            _ => {}
        }
        Ok(())
    }

    /// The control axis of the channel (roll, pitch, yaw, heave).
    pub fn axis(&self) -> &'static str {
        axis_of(&self.channel)
    }

    /// Whether it is a disturbance input rather than a pilot command.
    pub fn is_disturbance(&self) -> bool {
        self.channel.starts_with("d_")
    }

    /// Amplitude in SI (rad, rad/s, m/s).
    pub fn amplitude_si(&self) -> f64 {
        let si = COMMANDS.iter().find(|(n, _)| *n == self.channel).map_or("", |(_, u)| *u);
        self.amplitude.value * factor(&self.amplitude.unit, si).unwrap_or(f64::NAN)
    }

    /// The input at time `t` (SI).
    pub fn value(&self, t: f64) -> f64 {
        let a = self.amplitude_si();
        let s = t - self.start_s;
        if s < 0.0 {
            return 0.0;
        }
        match (self.shape, self.width_s.unwrap_or(0.0)) {
            (Shape::Step, _) => a,
            (Shape::Doublet, w) if s < w => a,
            (Shape::Doublet, w) if s < 2.0 * w => -a,
            (Shape::Doublet, _) => 0.0,
            (Shape::Ramp, w) => a * (s / w).min(1.0),
        }
    }

    /// The input sampled every `dt` seconds from 0 to `duration_s` (what a ZOH schedule holds).
    pub fn samples(&self, dt: f64) -> (Vec<f64>, Vec<f64>) {
        let n = (self.duration_s / dt).round() as usize;
        let time: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
        let values = time.iter().map(|&t| self.value(t)).collect();
        (time, values)
    }
}

/// One motor's records in a run (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct MotorTrace {
    /// Current (A).
    pub current: Vec<f64>,
    /// Terminal voltage (V).
    pub voltage: Vec<f64>,
    /// Motor torque on the rotor (N·m).
    pub torque: Vec<f64>,
    /// Rotor speed (rad/s).
    pub omega: Vec<f64>,
    /// Electrical power V·i (W).
    pub electrical_power: Vec<f64>,
    /// Shaft power Q·Ω (W).
    pub shaft_power: Vec<f64>,
}

/// The drive-system records of one run: time, the four motors, the axis-aligned currents
/// (I0, I1s, I1c, I0d of the inverse mixer) and the total electrical power.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveRun {
    /// Time (s).
    pub time: Vec<f64>,
    /// Per motor.
    pub motors: Vec<MotorTrace>,
    /// Axis currents: heave, roll, pitch, yaw (A).
    pub axis_current: [Vec<f64>; 4],
    /// Total electrical power (W).
    pub total_power: Vec<f64>,
}

/// Axis names of [`DriveRun::axis_current`].
pub const AXES: [&str; 4] = ["heave", "roll", "pitch", "yaw"];

fn column(log: &TimeSeries, name: &str) -> Result<Vec<f64>, ManoeuvreError> {
    log.data(name).map(|d| d.to_vec()).map_err(|_| ManoeuvreError::Log(format!("the run log has no '{name}'")))
}

impl DriveRun {
    /// Reads the records of an `EvtolSim` run log (I1..4, V1..4, Q1..4, Omega1..4, I0 I1s I1c I0d,
    /// P_total).
    pub fn from_log(log: &TimeSeries) -> Result<Self, ManoeuvreError> {
        let mut motors = Vec::with_capacity(4);
        for k in 1..=4 {
            let current = column(log, &format!("I{k}"))?;
            let voltage = column(log, &format!("V{k}"))?;
            let torque = column(log, &format!("Q{k}"))?;
            let omega = column(log, &format!("Omega{k}"))?;
            let electrical_power = current.iter().zip(&voltage).map(|(i, v)| i * v).collect();
            let shaft_power = torque.iter().zip(&omega).map(|(q, w)| q * w).collect();
            motors.push(MotorTrace { current, voltage, torque, omega, electrical_power, shaft_power });
        }
        let axis_current = [column(log, "I0")?, column(log, "I1s")?, column(log, "I1c")?, column(log, "I0d")?];
        Ok(Self { time: log.time.clone(), motors, axis_current, total_power: column(log, "P_total")? })
    }

    fn record(&self, k: usize) -> MotorRecord<'_> {
        let m = &self.motors[k];
        MotorRecord { current: &m.current, voltage: &m.voltage, torque: &m.torque, omega: &m.omega }
    }

    /// The axis whose current has moved most from its value at the start of the run at sample
    /// `j`: the axis that sets a peak there.
    pub fn axis_at(&self, j: usize) -> &'static str {
        let mut best = (0, -1.0);
        for (a, c) in self.axis_current.iter().enumerate() {
            let d = (c[j] - c[0]).abs();
            if d > best.1 {
                best = (a, d);
            }
        }
        AXES[best.0]
    }

    /// Peaks, their times and axes, and the energy balance of every motor (winding resistance
    /// `resistance_ohm`).
    pub fn summary(&self, resistance_ohm: f64) -> Result<DriveSummary, ManoeuvreError> {
        let mut motors = Vec::with_capacity(4);
        for k in 0..self.motors.len() {
            let rec = self.record(k);
            let p = peaks(&self.time, &rec).map_err(|e| ManoeuvreError::Log(e.to_string()))?;
            let e = energy_balance(&self.time, &rec, resistance_ohm).map_err(|e| ManoeuvreError::Log(e.to_string()))?;
            let at = |pk: &Peak| self.time.iter().position(|&t| t == pk.time_s).unwrap_or(0);
            let hover_current = self.motors[k].current[0];
            let increment: Vec<f64> = self.motors[k].current.iter().map(|i| i - hover_current).collect();
            let inc = peak(&self.time, &increment).expect("non-empty run");
            motors.push(MotorSummary {
                motor: k + 1,
                current_axis: self.axis_at(at(&p.current)),
                torque_axis: self.axis_at(at(&p.torque)),
                hover_current_a: hover_current,
                current_increment: inc,
                peaks: p,
                energy: e,
            });
        }
        let total_power = peak(&self.time, &self.total_power).expect("non-empty run");
        let power_axis = self.axis_at(self.time.iter().position(|&t| t == total_power.time_s).unwrap_or(0));
        Ok(DriveSummary { motors, total_power, power_axis })
    }
}

/// Peaks and energy of one motor in one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotorSummary {
    /// Motor number (1–4).
    pub motor: usize,
    /// Peaks of current, torque, electrical and shaft power.
    pub peaks: MotorPeaks,
    /// Axis whose current sets the current peak.
    pub current_axis: &'static str,
    /// Axis whose current sets the torque peak.
    pub torque_axis: &'static str,
    /// Current at the start of the run (hover) (A).
    pub hover_current_a: f64,
    /// Largest |current − hover current| and its time (A).
    pub current_increment: Peak,
    /// Energy balance over the run.
    pub energy: EnergyBalance,
}

/// Every motor of one run, and the total electrical power's peak.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DriveSummary {
    /// Per motor.
    pub motors: Vec<MotorSummary>,
    /// Peak total electrical power (W) and its time.
    pub total_power: Peak,
    /// Axis whose current has moved most at the power peak.
    pub power_axis: &'static str,
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
[[manoeuvre]]
name = "roll-doublet"
channel = "phi_cmd"
shape = "doublet"
amplitude = { value = 10.0, unit = "deg" }
start_s = 1.0
width_s = 1.0
duration_s = 8.0
"#;

    #[test]
    fn shapes_in_si() {
        let f = ManoeuvreFile::from_toml_str(FILE).unwrap();
        let m = &f.manoeuvre[0];
        let a = 10f64.to_radians();
        assert_eq!([m.value(0.5), m.value(1.0), m.value(1.99), m.value(2.0), m.value(3.0)], [0.0, a, a, -a, 0.0]);
        let ramp = Manoeuvre { shape: Shape::Ramp, width_s: Some(2.0), ..m.clone() };
        assert!((ramp.value(2.0) - 0.5 * a).abs() < 1e-15 && (ramp.value(5.0) - a).abs() < 1e-15);
        assert_eq!(m.axis(), "roll");
        let (t, v) = m.samples(0.01);
        assert_eq!(t.len(), 801);
        assert_eq!(v[150], a);
    }

    #[test]
    fn bad_files_name_the_field() {
        let e = ManoeuvreFile::from_toml_str(&FILE.replace("phi_cmd", "u_cmd")).unwrap_err().to_string();
        assert!(e.starts_with("manoeuvre[0].channel: the controller has no channel \"u_cmd\""), "{e}");
        let e = ManoeuvreFile::from_toml_str(&FILE.replace("\"deg\"", "\"m/s\"")).unwrap_err().to_string();
        assert!(e.starts_with("manoeuvre[0].amplitude.unit"), "{e}");
        let e = ManoeuvreFile::from_toml_str(&FILE.replace("width_s = 1.0", "width_s = 4.0")).unwrap_err().to_string();
        assert!(e.contains("width_s") && e.contains("after duration_s"), "{e}");
        let e = ManoeuvreFile::from_toml_str(&FILE.replace("start_s", "begin_s")).unwrap_err().to_string();
        assert!(e.contains("line") && e.contains("begin_s"), "{e}");
        let e = ManoeuvreFile::from_toml_str(&format!("{FILE}{FILE}")).unwrap_err().to_string();
        assert!(e.contains("used twice"), "{e}");
    }
}
