//! Loading any vehicle model file by its `kind = "..."` key into [`Model`], and the operations
//! every command needs from a vehicle (trim, linearise, fly an excitation with an optional
//! stabiliser), as the [`Aircraft`] trait.
//!
//! Adding a vehicle is adding a variant: one arm in [`ModelFile`] (its file schema, with
//! `deny_unknown_fields`), one in [`Model`], an `impl Aircraft` for the resolved model, and one
//! line in [`Model::aircraft`]. The commands (`idtool trim | linearize | sweep | simulate`) only
//! talk to `dyn Aircraft`.

use idtool_lti::Ss;
use idtool_signal::TimeSeries;
use idtool_sim::{SimError, StopReason, TrimStatus};
use serde::Deserialize;

use crate::evtol::{Evtol, EvtolFile};
use crate::srfv::{Srfv, SrfvFile};
use crate::wrfv::{Wrfv, WrfvFile};

/// The crate's error: bad model files and requests that cannot be met. Numerical outcomes (a
/// trim that did not converge, a run that diverged) are statuses, not errors.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ModelError {
    /// A field has a value outside its range.
    #[error("field '{field}' = {value}: expected {expected}")]
    Field {
        /// Dotted path of the field (`rotor.radius_m`).
        field: String,
        /// The value given.
        value: f64,
        /// What a valid value is.
        expected: String,
    },
    /// A table the model needs is missing.
    #[error("missing table [{field}]: {why}")]
    Missing {
        /// Table name.
        field: String,
        /// Why it is needed.
        why: String,
    },
    /// A table that this kind of model does not use is present.
    #[error("table [{field}] does not belong here: {why}")]
    Unexpected {
        /// Table name.
        field: String,
        /// Why it is not used.
        why: String,
    },
    /// The file is not valid TOML or does not match the schema of its kind.
    #[error("{0}")]
    Parse(String),
    /// A name (input, state, output, axis) the model does not have.
    #[error("no {kind} '{name}' (available: {available})")]
    UnknownName {
        /// What was looked up.
        kind: String,
        /// The name given.
        name: String,
        /// The names that exist.
        available: String,
    },
    /// A request the model cannot meet (a trim beyond its thrust, a stabiliser without authority).
    #[error("{0}")]
    Infeasible(String),
    /// Invalid input to the simulation framework.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// A model file as written, dispatched on its `kind` key.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ModelFile {
    /// `kind = "evtol"`: the NASA quadcopter of the eVTOL paper ([`crate::evtol`]).
    Evtol(EvtolFile),
    /// `kind = "wrfv"`: the two-wheeled rolling-flying vehicle ([`crate::wrfv`]).
    Wrfv(WrfvFile),
    /// `kind = "srfv"`: the spherical rolling-flying vehicle ([`crate::srfv`]).
    Srfv(SrfvFile),
}

/// A loaded, checked model.
#[derive(Debug, Clone)]
pub enum Model {
    /// The eVTOL quadcopter.
    Evtol(Box<Evtol>),
    /// The two-wheeled rolling-flying vehicle.
    Wrfv(Box<Wrfv>),
    /// The spherical rolling-flying vehicle.
    Srfv(Box<Srfv>),
}

impl ModelFile {
    /// Checks the values and resolves the model.
    pub fn build(self) -> Result<Model, ModelError> {
        match self {
            ModelFile::Evtol(f) => Ok(Model::Evtol(Box::new(Evtol::new(f)?))),
            ModelFile::Wrfv(f) => Ok(Model::Wrfv(Box::new(Wrfv::new(f)?))),
            ModelFile::Srfv(f) => Ok(Model::Srfv(Box::new(Srfv::new(f)?))),
        }
    }
}

impl Model {
    /// Parses and checks a model file's text (the CLI reads the file and reports the path).
    pub fn from_toml_str(text: &str) -> Result<Model, ModelError> {
        let file: ModelFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start].lines().count().max(1));
            let msg = e.message().replace('\n', " ");
            ModelError::Parse(match line {
                Some(l) => format!("line {l}: {msg}"),
                None => msg,
            })
        })?;
        file.build()
    }

    /// The model behind the common operations.
    pub fn aircraft(&self) -> &dyn Aircraft {
        match self {
            Model::Evtol(m) => m.as_ref(),
            Model::Wrfv(m) => m.as_ref(),
            Model::Srfv(m) => m.as_ref(),
        }
    }
}

/// One named result with its unit (`Omega1`, 71.35, `rad/s`).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedValue {
    /// Name (field vocabulary, unit-free).
    pub name: String,
    /// Value.
    pub value: f64,
    /// Unit (`rad/s`, `deg`, `N`, `-`).
    pub unit: String,
    /// One-line description.
    pub description: String,
}

impl NamedValue {
    /// A named value.
    pub fn new(name: &str, value: f64, unit: &str, description: &str) -> Self {
        Self { name: name.into(), value, unit: unit.into(), description: description.into() }
    }
}

/// What to trim for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimRequest {
    /// Level forward ground speed, north (m/s) (default: 0, hover).
    pub speed: f64,
}

impl Default for TrimRequest {
    fn default() -> Self {
        Self { speed: 0.0 }
    }
}

/// A trimmed operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct TrimPoint {
    /// Solver outcome.
    pub status: TrimStatus,
    /// Newton iterations.
    pub iterations: usize,
    /// Largest residual (in the residuals' units).
    pub max_residual: f64,
    /// State of the vehicle's trim/linearisation view.
    pub x: Vec<f64>,
    /// Inputs of that view.
    pub u: Vec<f64>,
    /// Controls, rotor speeds, forces, power, current: what a person wants to read.
    pub values: Vec<NamedValue>,
}

impl TrimPoint {
    /// The value called `name`.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|v| v.name == name).map(|v| v.value)
    }
}

/// Which perturbation model to return.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduction {
    /// Every state of the trim view (eVTOL: 12 rigid-body, 36 rotor, 4 rotor speeds).
    Full,
    /// Rotor (flap and inflow) states statically condensed (Eq. 7): 16 states for variable RPM,
    /// 12 for variable pitch (perfect governor, rotor-speed rows and columns dropped).
    Condensed,
    /// Condensed, then heading and position dropped: [u v w p q r φ θ] (+ Ω1..4 for variable RPM).
    EightState,
}

/// A perturbation model with units.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearModel {
    /// Δẋ = AΔx + BΔu, Δy = CΔx + DΔu; outputs are the states followed by the vehicle's outputs.
    pub ss: Ss,
    /// State units.
    pub state_units: Vec<String>,
    /// Input units.
    pub input_units: Vec<String>,
    /// Output units.
    pub output_units: Vec<String>,
}

/// Low-gain attitude/velocity hold wrapped around the bare airframe during a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilizerSettings {
    /// Attitude-loop natural frequency, roll and pitch (rad/s) (default: 3.0: with this vehicle's
    /// control power a 1° θ1s sweep at ω_min then moves the attitude by about 7°).
    pub attitude_omega: f64,
    /// Heading-loop natural frequency (rad/s) (default: 1.0).
    pub heading_omega: f64,
    /// Damping ratio of the attitude and heading loops (-) (default: 0.7).
    pub damping: f64,
    /// Attitude command per unit horizontal velocity (rad per m/s) (default: 0.05, a velocity
    /// loop near g·0.05 ≈ 0.5 rad/s).
    pub velocity_gain: f64,
    /// Vertical-velocity feedback, as a closed-loop heave pole (rad/s) added to the bare
    /// airframe's (default: 0.5).
    pub heave_gain: f64,
    /// Height feedback (1/s²) (default: 0.05).
    pub height_gain: f64,
}

impl Default for StabilizerSettings {
    fn default() -> Self {
        Self { attitude_omega: 3.0, heading_omega: 1.0, damping: 0.7, velocity_gain: 0.05, heave_gain: 0.5, height_gain: 0.05 }
    }
}

/// A flight to fly from trim: perturbation inputs tabulated in time, added to the trim inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightPlan {
    /// Sample times of the excitation (s), strictly increasing, from 0.
    pub time: Vec<f64>,
    /// Excitation per input, `(input name, values in the input's SI unit)`.
    pub excitation: Vec<(String, Vec<f64>)>,
    /// Length of the run (s).
    pub duration: f64,
    /// Wrap the stabiliser around the bare airframe (excitation then enters at the mixer input).
    pub stabilize: Option<StabilizerSettings>,
    /// Integration step (s); `None` uses the model file's.
    pub step: Option<f64>,
    /// Log rate (Hz); `None` uses the model file's.
    pub log_rate_hz: Option<f64>,
}

/// What a flight produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// Time histories: states, mixer inputs (the identification inputs), `<input>_exc` (the
    /// designed excitation alone), outputs. Every sample finite.
    pub log: TimeSeries,
    /// Why the run ended.
    pub stop: StopReason,
    /// The trim the run started from.
    pub trim: TrimPoint,
    /// Integration step used (s).
    pub step: f64,
    /// Real time spent integrating (s).
    pub wall_time: f64,
}

/// What every vehicle offers the commands.
pub trait Aircraft {
    /// Short name from the model file.
    fn name(&self) -> &str;
    /// The inputs that can be excited (mixer inputs of the flown vehicle) with their units.
    fn excitation_inputs(&self) -> Vec<(String, String)>;
    /// Trims the vehicle.
    fn trim(&self, request: &TrimRequest) -> Result<TrimPoint, ModelError>;
    /// Perturbation model about `trim`.
    fn linearize(&self, trim: &TrimPoint, reduction: Reduction) -> Result<LinearModel, ModelError>;
    /// Flies `plan` on the nonlinear model from `trim`; `progress` gets the fraction done.
    fn fly(&self, trim: &TrimPoint, plan: &FlightPlan, progress: Option<&mut dyn FnMut(f64)>) -> Result<Flight, ModelError>;
    /// Default integration step (s) and log rate (Hz).
    fn sim_defaults(&self) -> (f64, f64);
}

/// Flies the designed `excitation` on `input` (a mixer input of [`Aircraft::excitation_inputs`],
/// amplitude in its SI unit) from `trim`, for the excitation's whole duration, optionally with the
/// low-gain stabiliser. The excitation is sampled at the integration step (default: the model
/// file's) and linearly interpolated between samples. This is what `idtool sweep` and the demo's
/// sweeps and doublets call.
pub fn fly_excitation(
    aircraft: &dyn Aircraft,
    trim: &TrimPoint,
    input: &str,
    excitation: &dyn idtool_signal::excitation::Excitation,
    stabilize: Option<StabilizerSettings>,
    progress: Option<&mut dyn FnMut(f64)>,
) -> Result<Flight, ModelError> {
    let (step, _) = aircraft.sim_defaults();
    let (time, values) = excitation.sample(step).map_err(|e| ModelError::Infeasible(format!("excitation: {e}")))?;
    let duration = *time.last().unwrap_or(&0.0);
    let plan = FlightPlan {
        time,
        excitation: vec![(input.to_string(), values)],
        duration,
        stabilize,
        step: None,
        log_rate_hz: None,
    };
    aircraft.fly(trim, &plan, progress)
}
