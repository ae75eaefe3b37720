//! Excitation signals for system identification flight tests, each a settings struct with
//! documented defaults and `validate()`, evaluated as a function of time (`value(t)`) or sampled
//! (`sample(dt)` → `(t, u)`):
//!
//! - [`LogSweep`]: the exponential (logarithmic) frequency sweep a flight-test engineer flies —
//!   trim hold, a dwell at ω_min, the sweep to ω_max with fade-in and fade-out, repeated, trim
//!   hold — with the record length tied to ω_min (T_rec ≥ 5·2π/ω_min by default, Tischler &
//!   Remple's guideline). The frequency law is the pure exponential ω = ω_min (ω_max/ω_min)^(τ/T)
//!   or Tischler's `ω = ω_min + C2 (e^(C1 τ/T) − 1)(ω_max − ω_min)`.
//! - [`ArduPilotChirp`]: ArduPilot's SYSID chirp (`libraries/AP_Math/chirp.cpp`), formula for
//!   formula, so a replay of a firmware test can be regenerated sample by sample.
//! - [`Pulses`]: steps, doublets and 3-2-1-1 sequences.
//! - [`Sequence`]: any of these one after another.
//! - [`Multisine`]: orthogonal multisines for simultaneous multi-axis excitation: each input
//!   gets a disjoint set of harmonics of 2π/T, Schroeder-phased for a low peak factor, so the
//!   inputs are uncorrelated over each period.
//!
//! Frequencies are rad/s, times s, amplitudes in the excited input's own unit. Nothing here
//! knows about vehicles: the sweep command of the binary turns these into input schedules.

use crate::SeriesError;
use crate::TimeSeries;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

fn bad(field: &str, value: f64, expected: &str) -> SeriesError {
    SeriesError::Setting { field: field.into(), value, expected: expected.into() }
}

fn positive(field: &str, v: f64) -> Result<(), SeriesError> {
    if v > 0.0 && v.is_finite() { Ok(()) } else { Err(bad(field, v, "finite and > 0")) }
}

fn non_negative(field: &str, v: f64) -> Result<(), SeriesError> {
    if v >= 0.0 && v.is_finite() { Ok(()) } else { Err(bad(field, v, "finite and >= 0")) }
}

/// A signal of time with a finite length: what every excitation here is.
pub trait Excitation {
    /// Value at time `t` (s) in the input's unit; zero before 0 and after [`Excitation::duration`].
    fn value(&self, t: f64) -> f64;
    /// Total length (s), holds included.
    fn duration(&self) -> f64;
    /// The signal sampled every `dt` seconds from 0 to the duration inclusive: `(t, u)`.
    fn sample(&self, dt: f64) -> Result<(Vec<f64>, Vec<f64>), SeriesError> {
        positive("dt", dt)?;
        let n = (self.duration() / dt * (1.0 + 1e-12) + 1e-9).floor() as usize + 1;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let u = t.iter().map(|&t| self.value(t)).collect();
        Ok((t, u))
    }
    /// The sampled signal as a one-channel [`TimeSeries`] called `name` in `unit`.
    fn to_series(&self, name: &str, unit: &str, dt: f64) -> Result<TimeSeries, SeriesError> {
        let (t, u) = self.sample(dt)?;
        let mut s = TimeSeries::new(t);
        s.push(name, unit, u)?;
        Ok(s)
    }
}

/// Raised-cosine fade: 0 → 1 over `t_fade` seconds (`0.5 − 0.5 cos(π t / t_fade)`).
fn fade(t: f64, t_fade: f64) -> f64 {
    if t_fade <= 0.0 || t >= t_fade {
        1.0
    } else if t <= 0.0 {
        0.0
    } else {
        0.5 - 0.5 * (PI * t / t_fade).cos()
    }
}

/// The frequency law of a [`LogSweep`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SweepLaw {
    /// ω(τ) = ω_min (ω_max/ω_min)^(τ/T): equal time per octave (default).
    #[default]
    Exponential,
    /// Tischler & Remple's computer-generated sweep: ω(τ) = ω_min + K(ω_max − ω_min),
    /// K = C2 (e^(C1 τ/T) − 1), usually C1 = 4, C2 = 0.0187 (so K(T) ≈ 1.002).
    Tischler {
        /// C1 (-).
        c1: f64,
        /// C2 (-).
        c2: f64,
    },
}

/// An exponential frequency sweep with dwell, fades, repeats and trim holds.
///
/// Timeline: `trim_before` at zero, then `repeats` times [dwell at ω_min for `dwell_cycles`
/// cycles, sweep ω_min → ω_max over `sweep_time`] separated by `trim_between`, then `trim_after`
/// at zero. Each repeat is faded in over `fade_in` and out over `fade_out` (raised cosine), so the
/// input starts and ends at zero with zero slope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LogSweep {
    /// Lowest frequency ω_min (rad/s) (default: 0.3).
    pub omega_min: f64,
    /// Highest frequency ω_max (rad/s) (default: 20).
    pub omega_max: f64,
    /// Amplitude, in the input's unit (default: 1).
    pub amplitude: f64,
    /// Length of one repeat — dwell plus sweep — T_rec (s); `None` for 5·2π/ω_min, the shortest
    /// record that identifies ω_min reliably (default: None).
    pub record_time: Option<f64>,
    /// Cycles at ω_min before the frequency starts to rise (default: 2).
    pub dwell_cycles: f64,
    /// Fade-in time (s); `None` for one ω_min period (default: None).
    pub fade_in: Option<f64>,
    /// Fade-out time (s); `None` for ten ω_max periods (default: None).
    pub fade_out: Option<f64>,
    /// Trim hold before the first repeat (s) (default: 3).
    pub trim_before: f64,
    /// Trim hold between repeats (s) (default: 3).
    pub trim_between: f64,
    /// Trim hold after the last repeat (s) (default: 3).
    pub trim_after: f64,
    /// Number of sweeps concatenated (default: 2).
    pub repeats: usize,
    /// Frequency law (default: exponential).
    pub law: SweepLaw,
}

impl Default for LogSweep {
    fn default() -> Self {
        Self {
            omega_min: 0.3,
            omega_max: 20.0,
            amplitude: 1.0,
            record_time: None,
            dwell_cycles: 2.0,
            fade_in: None,
            fade_out: None,
            trim_before: 3.0,
            trim_between: 3.0,
            trim_after: 3.0,
            repeats: 2,
            law: SweepLaw::Exponential,
        }
    }
}

impl LogSweep {
    /// A default sweep between `omega_min` and `omega_max` (rad/s) with `amplitude`.
    pub fn new(omega_min: f64, omega_max: f64, amplitude: f64) -> Self {
        Self { omega_min, omega_max, amplitude, ..Self::default() }
    }

    /// Longest period of interest T_max = 2π/ω_min (s).
    pub fn t_max(&self) -> f64 {
        2.0 * PI / self.omega_min
    }

    /// T_rec of one repeat (s).
    pub fn record(&self) -> f64 {
        self.record_time.unwrap_or(5.0 * self.t_max())
    }

    /// Dwell time at ω_min (s).
    pub fn dwell(&self) -> f64 {
        self.dwell_cycles * self.t_max()
    }

    /// Time of the rising part of one repeat, T = T_rec − dwell (s).
    pub fn sweep_time(&self) -> f64 {
        self.record() - self.dwell()
    }

    fn fades(&self) -> (f64, f64) {
        (self.fade_in.unwrap_or(self.t_max()), self.fade_out.unwrap_or(10.0 * 2.0 * PI / self.omega_max))
    }

    /// Checks every field and their combination.
    pub fn validate(&self) -> Result<(), SeriesError> {
        positive("omega_min", self.omega_min)?;
        positive("omega_max", self.omega_max)?;
        if self.omega_max <= self.omega_min {
            return Err(bad("omega_max", self.omega_max, "> omega_min (rad/s)"));
        }
        if !self.amplitude.is_finite() {
            return Err(bad("amplitude", self.amplitude, "finite"));
        }
        non_negative("dwell_cycles", self.dwell_cycles)?;
        for (f, v) in [("trim_before", self.trim_before), ("trim_between", self.trim_between), ("trim_after", self.trim_after)] {
            non_negative(f, v)?;
        }
        if self.repeats == 0 {
            return Err(bad("repeats", 0.0, ">= 1"));
        }
        if let Some(r) = self.record_time {
            positive("record_time", r)?;
        }
        if self.sweep_time() <= 0.0 {
            return Err(bad("record_time", self.record(), "longer than the dwell (dwell_cycles·2π/omega_min)"));
        }
        let (fi, fo) = self.fades();
        non_negative("fade_in", fi)?;
        non_negative("fade_out", fo)?;
        if fi + fo > self.record() {
            return Err(bad("fade_out", fo, "fade_in + fade_out <= record_time"));
        }
        if let SweepLaw::Tischler { c1, c2 } = self.law {
            positive("law.c1", c1)?;
            positive("law.c2", c2)?;
        }
        Ok(())
    }

    /// Where the design departs from the flight-test guidelines (Tischler & Remple): record
    /// shorter than 4·T_max, fewer than 2 repeats, trim holds under 2 s. Empty when none.
    pub fn guideline_notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if self.record() < 4.0 * self.t_max() {
            notes.push(format!(
                "record time {:.1} s is below 4·2π/omega_min = {:.1} s: the lowest frequencies will have poor coherence",
                self.record(),
                4.0 * self.t_max()
            ));
        }
        if self.repeats < 2 {
            notes.push("a single sweep: 2–3 sweeps per axis are recommended".into());
        }
        if self.trim_before < 2.0 || self.trim_after < 2.0 {
            notes.push("trim holds shorter than 2 s before or after the sweeps".into());
        }
        notes
    }

    /// Phase ∫ω dτ of the rising part at τ seconds after the dwell (rad).
    fn sweep_phase(&self, tau: f64) -> f64 {
        let (w0, w1, t) = (self.omega_min, self.omega_max, self.sweep_time());
        match self.law {
            SweepLaw::Exponential => {
                let b = (w1 / w0).ln();
                w0 * t / b * ((b * tau / t).exp() - 1.0)
            }
            SweepLaw::Tischler { c1, c2 } => w0 * tau + (w1 - w0) * c2 * (t / c1 * ((c1 * tau / t).exp() - 1.0) - tau),
        }
    }

    fn sweep_omega(&self, tau: f64) -> f64 {
        let (w0, w1, t) = (self.omega_min, self.omega_max, self.sweep_time());
        match self.law {
            SweepLaw::Exponential => w0 * (w1 / w0).powf(tau / t),
            SweepLaw::Tischler { c1, c2 } => w0 + c2 * ((c1 * tau / t).exp() - 1.0) * (w1 - w0),
        }
    }

    /// Which repeat `t` falls in and the time since that repeat started, or `None` in a hold.
    fn locate(&self, t: f64) -> Option<(usize, f64)> {
        let rec = self.record();
        let mut s = t - self.trim_before;
        for k in 0..self.repeats {
            if s < 0.0 {
                return None;
            }
            if s <= rec {
                return Some((k, s));
            }
            s -= rec + self.trim_between;
        }
        None
    }

    /// Instantaneous frequency (rad/s) at `t`, `None` in the trim holds.
    pub fn omega_at(&self, t: f64) -> Option<f64> {
        let (_, s) = self.locate(t)?;
        Some(if s <= self.dwell() { self.omega_min } else { self.sweep_omega(s - self.dwell()) })
    }

    /// Start and end time (s) of each repeat, for the identification windows.
    pub fn segments(&self) -> Vec<(f64, f64)> {
        let rec = self.record();
        (0..self.repeats)
            .map(|k| {
                let a = self.trim_before + k as f64 * (rec + self.trim_between);
                (a, a + rec)
            })
            .collect()
    }
}

impl Excitation for LogSweep {
    fn value(&self, t: f64) -> f64 {
        let Some((_, s)) = self.locate(t) else { return 0.0 };
        let rec = self.record();
        let (fi, fo) = self.fades();
        let window = fade(s, fi) * fade(rec - s, fo);
        // The dwell starts at phase 0 and the sweep continues its phase, so the signal is smooth.
        let phase = if s <= self.dwell() { self.omega_min * s } else { self.omega_min * self.dwell() + self.sweep_phase(s - self.dwell()) };
        window * self.amplitude * phase.sin()
    }

    fn duration(&self) -> f64 {
        self.trim_before + self.repeats as f64 * self.record() + (self.repeats - 1) as f64 * self.trim_between + self.trim_after
    }
}

/// ArduPilot's SYSID chirp (`ArduPilot/ardupilot libraries/AP_Math/chirp.cpp`, `Chirp::update`),
/// in double precision. With B = ln(ω_max/ω_min), window w (raised-cosine fade-in over
/// `fade_in`, 1, raised-cosine fade-out over the last `fade_out` seconds of `record`):
///
/// ```text
/// 0 < t ≤ T_c:      y = w A sin(ω_min t − ω_min T_c)
/// T_c < t ≤ T_rec:  y = w A sin( ω_min (T_rec − T_c)/B · (exp(B (t − T_c)/(T_rec − T_c)) − 1) )
/// ```
///
/// and y = 0 outside (0, T_rec]. ArduCopter's SystemID mode passes T_c = 2/f_start (two cycles
/// at the start frequency) and waits `start_delay` before t = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArduPilotChirp {
    /// Start frequency ω_min = 2π·SID_F_START_HZ (rad/s) (default: 2π·0.5).
    pub omega_min: f64,
    /// Stop frequency ω_max = 2π·SID_F_STOP_HZ (rad/s) (default: 2π·40).
    pub omega_max: f64,
    /// Record length SID_T_REC (s) (default: 70).
    pub record: f64,
    /// Fade-in time SID_T_FADE_IN (s) (default: 15).
    pub fade_in: f64,
    /// Fade-out time SID_T_FADE_OUT (s) (default: 2).
    pub fade_out: f64,
    /// Constant-frequency time T_c (s); `None` for ArduCopter's 2/f_start (default: None).
    pub const_freq: Option<f64>,
    /// Magnitude SID_MAGNITUDE, in the input's unit (default: 1).
    pub amplitude: f64,
    /// Time before the chirp starts (ArduCopter: 1 s) (s) (default: 0).
    pub start_delay: f64,
}

impl Default for ArduPilotChirp {
    fn default() -> Self {
        Self {
            omega_min: 2.0 * PI * 0.5,
            omega_max: 2.0 * PI * 40.0,
            record: 70.0,
            fade_in: 15.0,
            fade_out: 2.0,
            const_freq: None,
            amplitude: 1.0,
            start_delay: 0.0,
        }
    }
}

impl ArduPilotChirp {
    /// T_c (s).
    pub fn t_const(&self) -> f64 {
        self.const_freq.unwrap_or(2.0 * 2.0 * PI / self.omega_min)
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SeriesError> {
        positive("omega_min", self.omega_min)?;
        positive("omega_max", self.omega_max)?;
        if self.omega_max < self.omega_min {
            return Err(bad("omega_max", self.omega_max, ">= omega_min (rad/s)"));
        }
        positive("record", self.record)?;
        non_negative("fade_in", self.fade_in)?;
        non_negative("fade_out", self.fade_out)?;
        non_negative("start_delay", self.start_delay)?;
        if !self.amplitude.is_finite() {
            return Err(bad("amplitude", self.amplitude, "finite"));
        }
        let tc = self.t_const();
        if !(tc >= 0.0 && tc < self.record) {
            return Err(bad("const_freq", tc, "in [0, record)"));
        }
        if self.fade_in + self.fade_out > self.record {
            return Err(bad("fade_out", self.fade_out, "fade_in + fade_out <= record"));
        }
        Ok(())
    }

    /// `(window, output, waveform frequency in rad/s)` at chirp time `t` (after the delay), exactly
    /// as `Chirp::update` computes them.
    pub fn update(&self, t: f64) -> (f64, f64, f64) {
        let (rec, fi, fo, tc) = (self.record, self.fade_in, self.fade_out, self.t_const());
        let (w_min, w_max) = (self.omega_min, self.omega_max);
        let window = if t <= 0.0 {
            0.0
        } else if t <= fi {
            0.5 - 0.5 * (PI * t / fi).cos()
        } else if t <= rec - fo {
            1.0
        } else if t <= rec {
            0.5 - 0.5 * (PI * (t - (rec - fo)) / fo + PI).cos()
        } else {
            0.0
        };
        let a = self.amplitude;
        if t <= 0.0 {
            (window, 0.0, w_min)
        } else if t <= tc {
            (window, window * a * (w_min * t - w_min * tc).sin(), w_min)
        } else if t <= rec {
            if w_min == w_max {
                (window, window * a * (w_min * t).sin(), w_min)
            } else {
                let b = (w_max / w_min).ln();
                let e = (b * (t - tc) / (rec - tc)).exp();
                (window, window * a * ((w_min * (rec - tc) / b) * (e - 1.0)).sin(), w_min * e)
            }
        } else {
            (window, 0.0, w_max)
        }
    }

    /// Instantaneous frequency (rad/s) at time `t` including the start delay.
    pub fn omega_at(&self, t: f64) -> f64 {
        self.update(t - self.start_delay).2
    }
}

impl Excitation for ArduPilotChirp {
    fn value(&self, t: f64) -> f64 {
        self.update(t - self.start_delay).1
    }

    fn duration(&self) -> f64 {
        self.start_delay + self.record
    }
}

/// The shape of a [`Pulses`] sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PulseShape {
    /// +A held for one pulse width.
    Step,
    /// +A, −A, each one pulse width (default).
    #[default]
    Doublet,
    /// +A for 3, −A for 2, +A for 1, −A for 1 pulse widths (the 3-2-1-1 of flight testing).
    ThreeTwoOneOne,
}

impl PulseShape {
    /// (sign, widths) of each segment.
    fn segments(&self) -> &'static [(f64, f64)] {
        match self {
            PulseShape::Step => &[(1.0, 1.0)],
            PulseShape::Doublet => &[(1.0, 1.0), (-1.0, 1.0)],
            PulseShape::ThreeTwoOneOne => &[(1.0, 3.0), (-1.0, 2.0), (1.0, 1.0), (-1.0, 1.0)],
        }
    }
}

/// A step, doublet or 3-2-1-1 between trim holds; optionally repeated.
///
/// The doublet's energy peaks near ω ≈ 2.3/Δt (rad/s); a 3-2-1-1 spreads it over roughly
/// 0.3/Δt … 4/Δt. Choose `pulse_width` Δt from the band of interest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pulses {
    /// Shape (default: doublet).
    pub shape: PulseShape,
    /// Amplitude, in the input's unit (default: 1).
    pub amplitude: f64,
    /// Width Δt of the unit pulse (s) (default: 1).
    pub pulse_width: f64,
    /// Hold at zero before the sequence (s) (default: 2).
    pub trim_before: f64,
    /// Hold at zero after the sequence (s) (default: 5).
    pub trim_after: f64,
    /// Number of sequences, separated by `trim_after` (default: 1).
    pub repeats: usize,
}

impl Default for Pulses {
    fn default() -> Self {
        Self { shape: PulseShape::Doublet, amplitude: 1.0, pulse_width: 1.0, trim_before: 2.0, trim_after: 5.0, repeats: 1 }
    }
}

impl Pulses {
    /// A sequence of `shape` with `amplitude` and unit width `pulse_width` (s).
    pub fn new(shape: PulseShape, amplitude: f64, pulse_width: f64) -> Self {
        Self { shape, amplitude, pulse_width, ..Self::default() }
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SeriesError> {
        positive("pulse_width", self.pulse_width)?;
        non_negative("trim_before", self.trim_before)?;
        non_negative("trim_after", self.trim_after)?;
        if !self.amplitude.is_finite() {
            return Err(bad("amplitude", self.amplitude, "finite"));
        }
        if self.repeats == 0 {
            return Err(bad("repeats", 0.0, ">= 1"));
        }
        Ok(())
    }

    fn active(&self) -> f64 {
        self.shape.segments().iter().map(|s| s.1).sum::<f64>() * self.pulse_width
    }
}

impl Excitation for Pulses {
    fn value(&self, t: f64) -> f64 {
        let period = self.active() + self.trim_after;
        let s = t - self.trim_before;
        if s < 0.0 {
            return 0.0;
        }
        let k = (s / period).floor();
        if k >= self.repeats as f64 {
            return 0.0;
        }
        // Segments are half-open [start, end): the value at a switching time is the new level.
        let mut r = s - k * period;
        for &(sign, w) in self.shape.segments() {
            let len = w * self.pulse_width;
            if r < len {
                return sign * self.amplitude;
            }
            r -= len;
        }
        0.0
    }

    fn duration(&self) -> f64 {
        self.trim_before + self.repeats as f64 * (self.active() + self.trim_after)
    }
}

/// Orthogonal multisine for `n_inputs` simultaneous inputs (Morelli's orthogonal optimised
/// multisines, with Schroeder phases instead of the phase optimisation).
///
/// The harmonics k·ω0 of ω0 = 2π/`period` that lie in [ω_min, ω_max] are dealt round-robin to
/// the inputs (input j gets the j-th, (j+n)-th, ... harmonic), so the sets are disjoint and the
/// inputs are orthogonal over every whole period, at every lag. Each input's components have
/// equal amplitude and Schroeder phases φ_i = −π i(i−1)/N_j (i = 1..N_j), which keep the peak
/// factor (peak/RMS) typically between 1.4 and 2 instead of the √(2 N_j) of equal phases; the sum
/// is scaled so that its peak over the period equals `amplitude`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Multisine {
    /// Number of inputs excited together (default: 1).
    pub n_inputs: usize,
    /// Period T (s); the frequency resolution is ω0 = 2π/T (default: 20).
    pub period: f64,
    /// Lowest frequency (rad/s), raised to at least ω0 (default: 0.5).
    pub omega_min: f64,
    /// Highest frequency (rad/s) (default: 15).
    pub omega_max: f64,
    /// Peak amplitude of each input, in its unit (default: 1).
    pub amplitude: f64,
    /// Number of periods (default: 3).
    pub periods: usize,
    /// Raised-cosine fade-in and fade-out at the ends of the record (s); 0 for none (a whole
    /// number of undisturbed periods is what keeps the orthogonality exact) (default: 0).
    pub fade: f64,
}

impl Default for Multisine {
    fn default() -> Self {
        Self { n_inputs: 1, period: 20.0, omega_min: 0.5, omega_max: 15.0, amplitude: 1.0, periods: 3, fade: 0.0 }
    }
}

/// The designed components of one multisine input.
#[derive(Debug, Clone, PartialEq)]
pub struct MultisineInput {
    /// Harmonic numbers k (frequency k·ω0).
    pub harmonics: Vec<usize>,
    /// Frequencies k·ω0 (rad/s).
    pub omega: Vec<f64>,
    /// Phases (rad).
    pub phase: Vec<f64>,
    /// Common amplitude of each component (input unit), after peak scaling.
    pub component_amplitude: f64,
}

impl Multisine {
    /// Checks every field and that each input gets at least one harmonic.
    pub fn validate(&self) -> Result<(), SeriesError> {
        if self.n_inputs == 0 {
            return Err(bad("n_inputs", 0.0, ">= 1"));
        }
        positive("period", self.period)?;
        positive("omega_min", self.omega_min)?;
        positive("omega_max", self.omega_max)?;
        if self.omega_max < self.omega_min {
            return Err(bad("omega_max", self.omega_max, ">= omega_min (rad/s)"));
        }
        if self.periods == 0 {
            return Err(bad("periods", 0.0, ">= 1"));
        }
        non_negative("fade", self.fade)?;
        if !self.amplitude.is_finite() {
            return Err(bad("amplitude", self.amplitude, "finite"));
        }
        let (k0, k1) = self.harmonic_range();
        if k1 < k0 || k1 + 1 - k0 < self.n_inputs {
            return Err(bad(
                "period",
                self.period,
                &format!("long enough that [omega_min, omega_max] holds at least n_inputs = {} harmonics of 2π/period", self.n_inputs),
            ));
        }
        Ok(())
    }

    fn omega0(&self) -> f64 {
        2.0 * PI / self.period
    }

    fn harmonic_range(&self) -> (usize, usize) {
        let w0 = self.omega0();
        let k0 = ((self.omega_min / w0) - 1e-9).ceil().max(1.0) as usize;
        let k1 = ((self.omega_max / w0) + 1e-9).floor() as usize;
        (k0, k1)
    }

    /// Designs the components of every input (harmonic sets, Schroeder phases, peak scaling).
    pub fn design(&self) -> Result<Vec<MultisineInput>, SeriesError> {
        self.validate()?;
        let (k0, k1) = self.harmonic_range();
        let w0 = self.omega0();
        let mut out = Vec::with_capacity(self.n_inputs);
        for j in 0..self.n_inputs {
            let harmonics: Vec<usize> = (k0..=k1).skip(j).step_by(self.n_inputs).collect();
            let nj = harmonics.len() as f64;
            let phase: Vec<f64> = (1..=harmonics.len()).map(|i| -PI * (i * (i - 1)) as f64 / nj).collect();
            let omega: Vec<f64> = harmonics.iter().map(|&k| k as f64 * w0).collect();
            // Peak of the unit-amplitude sum over one period: a grid of 32 points per period of
            // the highest harmonic, then golden-section refinement of every grid maximum within
            // 2 % of the largest (the true peak lies between grid points).
            let sum = |t: f64| omega.iter().zip(&phase).map(|(w, p)| (w * t + p).sin()).sum::<f64>().abs();
            let n_grid = 32 * k1.max(1);
            let dtg = self.period / n_grid as f64;
            let grid: Vec<f64> = (0..n_grid).map(|g| sum(g as f64 * dtg)).collect();
            let coarse = grid.iter().fold(0.0f64, |a, b| a.max(*b));
            let mut peak = coarse;
            for g in 0..n_grid {
                let (prev, next) = (grid[(g + n_grid - 1) % n_grid], grid[(g + 1) % n_grid]);
                if grid[g] >= prev && grid[g] >= next && grid[g] >= 0.98 * coarse {
                    let (mut a, mut b) = ((g as f64 - 1.0) * dtg, (g as f64 + 1.0) * dtg);
                    let r = 0.5 * (5f64.sqrt() - 1.0);
                    for _ in 0..60 {
                        let (c, d) = (b - r * (b - a), a + r * (b - a));
                        if sum(c) > sum(d) { b = d } else { a = c }
                    }
                    peak = peak.max(sum(0.5 * (a + b)));
                }
            }
            out.push(MultisineInput { harmonics, omega, phase, component_amplitude: self.amplitude / peak });
        }
        Ok(out)
    }

    /// The value of input `j` at `t` given its design.
    pub fn value_of(&self, input: &MultisineInput, t: f64) -> f64 {
        let total = self.period * self.periods as f64;
        if t < 0.0 || t > total {
            return 0.0;
        }
        let w = fade(t, self.fade) * fade(total - t, self.fade);
        w * input.component_amplitude * input.omega.iter().zip(&input.phase).map(|(om, p)| (om * t + p).sin()).sum::<f64>()
    }

    /// All inputs sampled every `dt` over `periods` periods: `(t, [u_0, u_1, ...])`. The last
    /// sample (at the record's end) is left out so that the record is a whole number of periods.
    pub fn sample(&self, dt: f64) -> Result<(Vec<f64>, Vec<Vec<f64>>), SeriesError> {
        positive("dt", dt)?;
        let design = self.design()?;
        if self.omega_max * dt >= PI {
            return Err(bad("dt", dt, "below π/omega_max (the highest component must be under Nyquist)"));
        }
        let n = (self.period * self.periods as f64 / dt * (1.0 + 1e-12)).floor() as usize;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let u = design.iter().map(|d| t.iter().map(|&t| self.value_of(d, t)).collect()).collect();
        Ok((t, u))
    }
}

/// One input of a designed [`Multisine`], usable wherever an [`Excitation`] is expected.
#[derive(Debug, Clone, PartialEq)]
pub struct MultisineChannel {
    /// The multisine it belongs to.
    pub multisine: Multisine,
    /// Its components.
    pub input: MultisineInput,
}

impl Excitation for MultisineChannel {
    fn value(&self, t: f64) -> f64 {
        self.multisine.value_of(&self.input, t)
    }

    fn duration(&self) -> f64 {
        self.multisine.period * self.multisine.periods as f64
    }
}

impl Multisine {
    /// Each input as its own [`Excitation`] (for flying one channel per vehicle input).
    pub fn channels(&self) -> Result<Vec<MultisineChannel>, SeriesError> {
        Ok(self.design()?.into_iter().map(|input| MultisineChannel { multisine: self.clone(), input }).collect())
    }
}

/// Excitations flown one after another (a sweep, then doublets for verification, ...): part k
/// starts when part k−1 ends.
#[derive(Default)]
pub struct Sequence {
    parts: Vec<Box<dyn Excitation>>,
}

impl std::fmt::Debug for Sequence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sequence").field("parts", &self.parts.len()).field("duration", &self.duration()).finish()
    }
}

impl Sequence {
    /// An empty sequence.
    pub fn new() -> Self {
        Self::default()
    }

    /// The sequence with `part` appended.
    pub fn then(mut self, part: impl Excitation + 'static) -> Self {
        self.parts.push(Box::new(part));
        self
    }

    /// Start time (s) of each part.
    pub fn starts(&self) -> Vec<f64> {
        let mut t = 0.0;
        self.parts
            .iter()
            .map(|p| {
                let s = t;
                t += p.duration();
                s
            })
            .collect()
    }
}

impl Excitation for Sequence {
    fn value(&self, t: f64) -> f64 {
        let mut start = 0.0;
        for p in &self.parts {
            let d = p.duration();
            if t >= start && t < start + d {
                return p.value(t - start);
            }
            start += d;
        }
        // The very end belongs to the last part.
        match self.parts.last() {
            Some(p) if (t - start).abs() <= 1e-12 * start.max(1.0) => p.value(p.duration()),
            _ => 0.0,
        }
    }

    fn duration(&self) -> f64 {
        self.parts.iter().map(|p| p.duration()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_sweep_frequency_runs_from_omega_min_to_omega_max() {
        let s = LogSweep::new(0.5, 12.0, 2.0);
        s.validate().unwrap();
        assert!((s.record() - 5.0 * 2.0 * PI / 0.5).abs() < 1e-12, "T_rec defaults to 5·2π/ω_min");
        let (a, b) = s.segments()[1];
        assert!((b - a - s.record()).abs() < 1e-12);
        // Instantaneous frequency from the numerical derivative of the phase: sample the signal's
        // phase through the analytic phase function at the ends of the rising part.
        let t_sweep0 = s.trim_before + s.dwell();
        let t_end = s.trim_before + s.record();
        let phase = |t: f64| {
            let tau = t - t_sweep0;
            s.omega_min * s.dwell() + s.sweep_phase(tau)
        };
        let h = 1e-5;
        let w_start = (phase(t_sweep0 + h) - phase(t_sweep0)) / h;
        let w_end = (phase(t_end) - phase(t_end - h)) / h;
        assert!((w_start - 0.5).abs() < 1e-3, "{w_start}");
        assert!((w_end - 12.0).abs() < 1e-2, "{w_end}");
        assert_eq!(s.omega_at(0.5), None);
        assert!((s.omega_at(t_end).unwrap() - 12.0).abs() < 1e-9);
        assert!((s.omega_at(s.trim_before + 1.0).unwrap() - 0.5).abs() < 1e-12);
        // Zero crossings of the signal itself give the local frequency: in the last 10 % of the
        // first sweep the half-periods shrink toward π/ω_max.
        let (t, u) = s.sample(0.001).unwrap();
        assert!(u.iter().all(|v| v.abs() <= 2.0 + 1e-12));
        assert_eq!(u[0], 0.0);
        assert_eq!(*u.last().unwrap(), 0.0);
        let crossings: Vec<f64> = (1..t.len()).filter(|&k| t[k] < t_end && t[k] > t_end - 3.0 && u[k - 1] * u[k] < 0.0).map(|k| t[k]).collect();
        let half = crossings.windows(2).map(|w| w[1] - w[0]).next_back().unwrap();
        assert!((PI / half - 12.0).abs() < 1.0, "local frequency {}", PI / half);
        assert!((s.duration() - (3.0 + 2.0 * s.record() + 3.0 + 3.0)).abs() < 1e-12);
    }

    #[test]
    fn tischler_law_reaches_omega_max() {
        let s = LogSweep { law: SweepLaw::Tischler { c1: 4.0, c2: 0.0187 }, ..LogSweep::new(0.4, 10.0, 1.0) };
        s.validate().unwrap();
        let t_end = s.trim_before + s.record();
        // K(T) = 0.0187(e⁴ − 1) = 1.00231: the published constants overshoot ω_max by 0.2 %.
        let k_end = 0.0187 * (4f64.exp() - 1.0);
        assert!((s.omega_at(t_end).unwrap() - (0.4 + k_end * 9.6)).abs() < 1e-9);
        // Phase derivative equals the stated ω(τ) in the middle of the sweep.
        let tau = 0.37 * s.sweep_time();
        let h = 1e-6;
        let w_num = (s.sweep_phase(tau + h) - s.sweep_phase(tau - h)) / (2.0 * h);
        assert!((w_num - s.sweep_omega(tau)).abs() < 1e-6);
    }

    #[test]
    fn log_sweep_validation() {
        assert!(LogSweep::new(2.0, 1.0, 1.0).validate().is_err());
        assert!(LogSweep { record_time: Some(5.0), ..LogSweep::new(0.5, 10.0, 1.0) }.validate().is_err());
        assert!(LogSweep { repeats: 0, ..LogSweep::default() }.validate().is_err());
        let short = LogSweep { record_time: Some(30.0), repeats: 1, ..LogSweep::new(0.5, 10.0, 1.0) };
        short.validate().unwrap();
        assert_eq!(short.guideline_notes().len(), 2);
        assert!(LogSweep::default().guideline_notes().is_empty());
    }

    #[test]
    #[allow(clippy::approx_constant)] // the oracle's ω_min = 2π·0.5 prints as π
    fn ardupilot_chirp_matches_the_formula_evaluated_in_python() {
        // Oracle: the chirp.cpp formula transcribed into Python (float64, math module) with
        // record 30 s, 0.5 → 10 Hz, fade in 5 s, fade out 2 s, T_c = 2/f_start = 4 s, A = 1.5;
        // rows are (t, output, waveform_freq_rads).
        let oracle = [
            (0.0, 0.0, 3.141592653589793),
            (1.3, -0.19140506417133832, 3.141592653589793),
            (3.999, -0.004261518307486847, 3.141592653589793),
            (4.0, 0.0, 3.141592653589793),
            (4.7, 1.1182741878749134, 3.405474270155264),
            (10.0, 1.3420801439931767, 6.271733039004552),
            (20.123, 0.2598279332304612, 20.134395205342376),
            (28.5, -1.1418685636808947, 52.859182903708536),
            (29.9, 0.002500015727689895, 62.112056224479524),
            (30.0, 0.0, 62.83185307179585),
            (31.0, 0.0, 62.83185307179586),
        ];
        let c = ArduPilotChirp {
            omega_min: 2.0 * PI * 0.5,
            omega_max: 2.0 * PI * 10.0,
            record: 30.0,
            fade_in: 5.0,
            fade_out: 2.0,
            const_freq: None,
            amplitude: 1.5,
            start_delay: 0.0,
        };
        c.validate().unwrap();
        assert!((c.t_const() - 4.0).abs() < 1e-12);
        for (t, y, w) in oracle {
            let (_, out, freq) = c.update(t);
            assert!((out - y).abs() < 1e-12, "t = {t}: {out} vs {y}");
            assert!((freq - w).abs() < 1e-12 * w, "t = {t}: {freq} vs {w}");
        }
        let delayed = ArduPilotChirp { start_delay: 1.0, ..c };
        assert!((delayed.value(11.0) - 1.3420801439931767).abs() < 1e-12);
        assert!((delayed.duration() - 31.0).abs() < 1e-12);
        assert!(ArduPilotChirp { fade_in: 29.0, ..c }.validate().is_err());
    }

    #[test]
    fn pulses_have_the_textbook_shapes() {
        let d = Pulses { trim_before: 1.0, trim_after: 1.0, ..Pulses::new(PulseShape::ThreeTwoOneOne, 2.0, 0.5) };
        d.validate().unwrap();
        let (_, u) = d.sample(0.25).unwrap();
        // 1 s trim, then 3×0.5 s at +2, 2×0.5 s at −2, 0.5 s +2, 0.5 s −2, 1 s trim.
        let expect = [0.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0, -2.0, -2.0, -2.0, -2.0, 2.0, 2.0, -2.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(u, expect);
        let doublet = Pulses { trim_before: 0.0, trim_after: 0.0, ..Pulses::new(PulseShape::Doublet, 1.0, 1.0) };
        // A doublet has zero mean: its integral over the sequence vanishes.
        let (_, u) = doublet.sample(0.001).unwrap();
        assert!(u.iter().sum::<f64>().abs() < 2.0, "{}", u.iter().sum::<f64>());
        let step = Pulses { trim_after: 0.0, ..Pulses::new(PulseShape::Step, 3.0, 4.0) };
        assert_eq!(step.value(1.99), 0.0);
        assert_eq!(step.value(2.0), 3.0);
        assert_eq!(step.value(5.99), 3.0);
        assert!(Pulses::new(PulseShape::Step, 1.0, 0.0).validate().is_err());
    }

    #[test]
    fn sequence_plays_parts_back_to_back() {
        let sweep = LogSweep { repeats: 1, ..LogSweep::new(1.0, 10.0, 0.5) };
        let doublet = Pulses::new(PulseShape::Doublet, 0.2, 0.5);
        let seq = Sequence::new().then(sweep).then(doublet);
        assert!((seq.duration() - (sweep.duration() + doublet.duration())).abs() < 1e-12);
        let t0 = seq.starts()[1];
        assert_eq!(t0, sweep.duration());
        for t in [0.0, 3.5, 7.25, 20.0] {
            assert_eq!(seq.value(t), sweep.value(t));
        }
        for t in [0.0, 2.1, 2.6, 3.0] {
            assert_eq!(seq.value(t0 + t), doublet.value(t));
        }
        assert_eq!(seq.value(seq.duration() + 1.0), 0.0);
    }

    #[test]
    fn multisine_inputs_are_orthogonal_over_the_period() {
        let m = Multisine { n_inputs: 3, period: 20.0, omega_min: 0.6, omega_max: 12.0, amplitude: 0.1, periods: 2, fade: 0.0 };
        let design = m.design().unwrap();
        // Harmonic sets are disjoint and cover the band.
        let mut all: Vec<usize> = design.iter().flat_map(|d| d.harmonics.clone()).collect();
        let n = all.len();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), n);
        assert!(design.iter().all(|d| (d.omega[0] >= 0.6) && *d.omega.last().unwrap() <= 12.0));
        let (t, u) = m.sample(0.01).unwrap();
        assert_eq!(t.len(), 4000);
        let energy: Vec<f64> = u.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
        // Circular cross-correlation over one period at several lags: zero to rounding.
        let np = 2000;
        for a in 0..3 {
            for b in 0..3 {
                if a == b {
                    continue;
                }
                for lag in [0usize, 1, 17, 333, 1999] {
                    let r: f64 = (0..np).map(|k| u[a][k] * u[b][(k + lag) % np]).sum();
                    assert!(r.abs() < 1e-10 * energy[a].max(energy[b]), "inputs {a},{b} lag {lag}: {r}");
                }
            }
        }
        // Peak scaling and a reasonable peak factor from the Schroeder phases.
        for x in &u {
            let peak = x.iter().fold(0.0f64, |p, v| p.max(v.abs()));
            let rms = (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
            assert!(peak <= 0.1 * (1.0 + 1e-9) && peak > 0.099, "peak {peak}");
            assert!(peak / rms < 2.0, "peak factor {}", peak / rms);
        }
        let ch = m.channels().unwrap();
        assert_eq!(ch.len(), 3);
        assert_eq!(ch[1].value(t[123]), u[1][123]);
        assert!((ch[2].duration() - 40.0).abs() < 1e-12);
        assert!(Multisine { n_inputs: 50, period: 5.0, ..m.clone() }.validate().is_err());
        assert!(m.sample(0.3).is_err(), "Nyquist");
    }
}
