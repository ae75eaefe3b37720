//! The firmwares' parameter definitions the writers check against (excerpts with their sources
//! in `toolbox/export/firmware/README.md`): name, type, default, bounds, unit, and the versions
//! that have the name. A name that the chosen version lacks is an error, never a silent write.

use crate::error::{ExportError, input};
use crate::table::ParamType;

/// A target firmware.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Firmware {
    /// PX4 multicopter (mc_rate_control, mc_att_control, mc_pos_control).
    Px4,
    /// ArduPilot Copter (AC_AttitudeControl_Multi, AC_PosControl).
    ArduPilot,
}

/// Versions the definitions cover, oldest first (major, minor).
pub const PX4_VERSIONS: &[(u32, u32)] = &[(1, 10), (1, 11), (1, 12), (1, 13), (1, 14), (1, 15), (1, 16)];
/// ArduPilot Copter versions the definitions cover.
pub const ARDUPILOT_VERSIONS: &[(u32, u32)] = &[(4, 0), (4, 1), (4, 2), (4, 3), (4, 4), (4, 5), (4, 6), (4, 7)];

/// Longest parameter name either firmware stores (MAVLink `param_id` is 16 characters; ArduPilot's
/// AP_MAX_NAME_SIZE is 16).
pub const MAX_NAME_LEN: usize = 16;

/// One parameter definition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Definition {
    /// Firmware.
    pub firmware: Firmware,
    /// Name.
    pub name: &'static str,
    /// Type.
    pub ty: ParamType,
    /// Default.
    pub default: f64,
    /// Minimum (`None`: not stated).
    pub min: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
    /// Unit.
    pub unit: &'static str,
    /// First version with the name.
    pub since: (u32, u32),
    /// Last version with the name (`None`: still there).
    pub until: Option<(u32, u32)>,
}

const fn px4(name: &'static str, default: f64, min: Option<f64>, max: Option<f64>, unit: &'static str) -> Definition {
    Definition { firmware: Firmware::Px4, name, ty: ParamType::Float, default, min, max, unit, since: (1, 10), until: None }
}

const fn ap(name: &'static str, default: f64, unit: &'static str) -> Definition {
    Definition { firmware: Firmware::ArduPilot, name, ty: ParamType::Float, default, min: None, max: None, unit, since: (4, 0), until: None }
}

/// Every definition (see the module documentation for the sources).
pub const DEFINITIONS: &[Definition] = &[
    px4("MC_ROLLRATE_P", 0.15, Some(0.01), Some(0.5), "1/(rad/s)"),
    px4("MC_ROLLRATE_I", 0.2, Some(0.0), None, "1/rad"),
    px4("MC_ROLLRATE_D", 0.003, Some(0.0), Some(0.01), "1/(rad/s^2)"),
    px4("MC_ROLLRATE_FF", 0.0, Some(0.0), None, "1/(rad/s)"),
    px4("MC_ROLLRATE_K", 1.0, Some(0.01), Some(5.0), "-"),
    px4("MC_PITCHRATE_P", 0.15, Some(0.01), Some(0.6), "1/(rad/s)"),
    px4("MC_PITCHRATE_I", 0.2, Some(0.0), None, "1/rad"),
    px4("MC_PITCHRATE_D", 0.003, Some(0.0), None, "1/(rad/s^2)"),
    px4("MC_PITCHRATE_FF", 0.0, Some(0.0), None, "1/(rad/s)"),
    px4("MC_PITCHRATE_K", 1.0, Some(0.01), Some(5.0), "-"),
    px4("MC_YAWRATE_P", 0.2, Some(0.0), Some(0.6), "1/(rad/s)"),
    px4("MC_YAWRATE_I", 0.1, Some(0.0), None, "1/rad"),
    px4("MC_YAWRATE_D", 0.0, Some(0.0), None, "1/(rad/s^2)"),
    px4("MC_YAWRATE_FF", 0.0, Some(0.0), None, "1/(rad/s)"),
    px4("MC_YAWRATE_K", 1.0, Some(0.01), Some(5.0), "-"),
    px4("MC_ROLL_P", 6.5, Some(0.0), Some(12.0), "1/s"),
    px4("MC_PITCH_P", 6.5, Some(0.0), Some(12.0), "1/s"),
    px4("MC_YAW_P", 2.8, Some(0.0), Some(5.0), "1/s"),
    px4("MPC_Z_VEL_P_ACC", 4.0, Some(2.0), Some(15.0), "1/s"),
    px4("MPC_Z_VEL_I_ACC", 2.0, Some(0.2), Some(3.0), "1/s^2"),
    Definition { until: Some((1, 10)), ..px4("MC_TPA_BREAK_P", 1.0, Some(0.0), Some(1.0), "-") },
    ap("ATC_RAT_RLL_P", 0.135, "1/(rad/s)"),
    ap("ATC_RAT_RLL_I", 0.135, "1/rad"),
    ap("ATC_RAT_RLL_D", 0.0036, "1/(rad/s^2)"),
    ap("ATC_RAT_RLL_FF", 0.0, "1/(rad/s)"),
    ap("ATC_RAT_RLL_FLTD", 20.0, "Hz"),
    ap("ATC_RAT_PIT_P", 0.135, "1/(rad/s)"),
    ap("ATC_RAT_PIT_I", 0.135, "1/rad"),
    ap("ATC_RAT_PIT_D", 0.0036, "1/(rad/s^2)"),
    ap("ATC_RAT_PIT_FF", 0.0, "1/(rad/s)"),
    ap("ATC_RAT_PIT_FLTD", 20.0, "Hz"),
    ap("ATC_RAT_YAW_P", 0.18, "1/(rad/s)"),
    ap("ATC_RAT_YAW_I", 0.018, "1/rad"),
    ap("ATC_RAT_YAW_D", 0.0, "1/(rad/s^2)"),
    ap("ATC_RAT_YAW_FF", 0.0, "1/(rad/s)"),
    ap("ATC_ANG_RLL_P", 4.5, "1/s"),
    ap("ATC_ANG_PIT_P", 4.5, "1/s"),
    ap("ATC_ANG_YAW_P", 4.5, "1/s"),
    Definition { until: Some((4, 6)), ..ap("PSC_VELZ_P", 5.0, "1/s") },
    Definition { since: (4, 1), until: Some((4, 6)), ..ap("PSC_VELZ_I", 0.0, "1/s^2") },
    Definition { since: (4, 7), ..ap("PSC_D_VEL_P", 5.0, "1/s") },
    Definition { since: (4, 7), ..ap("PSC_D_VEL_I", 0.0, "1/s^2") },
];

/// A firmware and version, parsed from `px4-1.14`, `ardupilot-4.5`, `px4` (newest), ….
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Version {
    /// Firmware.
    pub firmware: Firmware,
    /// (major, minor).
    pub number: (u32, u32),
}

impl Version {
    /// The newest covered version of `firmware`.
    pub fn newest(firmware: Firmware) -> Self {
        let list = match firmware {
            Firmware::Px4 => PX4_VERSIONS,
            Firmware::ArduPilot => ARDUPILOT_VERSIONS,
        };
        Self { firmware, number: *list.last().expect("non-empty") }
    }

    /// Parses `text` (`1.14`, `v1.14`, `1.14.3`) as a version of `firmware`.
    pub fn parse(firmware: Firmware, text: &str) -> Result<Self, ExportError> {
        let list = match firmware {
            Firmware::Px4 => PX4_VERSIONS,
            Firmware::ArduPilot => ARDUPILOT_VERSIONS,
        };
        let known = list.iter().map(|(a, b)| format!("{a}.{b}")).collect::<Vec<_>>().join(", ");
        let t = text.trim().trim_start_matches(['v', 'V']);
        let mut parts = t.split('.');
        let num = |p: Option<&str>| p.and_then(|s| s.parse::<u32>().ok());
        let (Some(a), Some(b)) = (num(parts.next()), num(parts.next())) else {
            return Err(input("--firmware", format!("'{text}' is not a version (expected MAJOR.MINOR, one of {known})")));
        };
        if !list.contains(&(a, b)) {
            return Err(input("--firmware", format!("unknown {} version {a}.{b} (known: {known})", firmware.name())));
        }
        Ok(Self { firmware, number: (a, b) })
    }

    /// The definition of `name` in this version: an error naming the versions that have it when
    /// this one does not, or when the name is longer than the firmware stores.
    pub fn definition(&self, name: &str) -> Result<&'static Definition, ExportError> {
        if name.len() > MAX_NAME_LEN {
            return Err(input(name, format!("{} characters: {} stores at most {MAX_NAME_LEN}", name.len(), self.firmware.name())));
        }
        let d = DEFINITIONS
            .iter()
            .find(|d| d.firmware == self.firmware && d.name == name)
            .ok_or_else(|| input(name, format!("no such {} parameter in the definitions checked against", self.firmware.name())))?;
        let (a, b) = self.number;
        if self.number < d.since || d.until.is_some_and(|u| self.number > u) {
            let range = match d.until {
                Some((ua, ub)) => format!("{}.{} to {ua}.{ub}", d.since.0, d.since.1),
                None => format!("{}.{} onwards", d.since.0, d.since.1),
            };
            return Err(input(name, format!("{} {a}.{b} has no such parameter (it exists in {range})", self.firmware.name())));
        }
        Ok(d)
    }

    /// `px4 1.16`.
    pub fn label(&self) -> String {
        format!("{} {}.{}", self.firmware.name(), self.number.0, self.number.1)
    }
}

impl Firmware {
    /// `px4`, `ardupilot`.
    pub fn name(&self) -> &'static str {
        match self {
            Firmware::Px4 => "px4",
            Firmware::ArduPilot => "ardupilot",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_version_gated() {
        let v = Version::parse(Firmware::Px4, "1.14").unwrap();
        assert_eq!(v.definition("MC_ROLLRATE_P").unwrap().default, 0.15);
        assert!(v.definition("MC_TPA_BREAK_P").unwrap_err().to_string().contains("1.10 to 1.10"));
        assert!(Version::parse(Firmware::Px4, "1.10").unwrap().definition("MC_TPA_BREAK_P").is_ok());
        let ap46 = Version::parse(Firmware::ArduPilot, "4.6").unwrap();
        assert!(ap46.definition("PSC_VELZ_P").is_ok() && ap46.definition("PSC_D_VEL_P").is_err());
        let ap47 = Version::parse(Firmware::ArduPilot, "4.7").unwrap();
        assert!(ap47.definition("PSC_VELZ_P").is_err() && ap47.definition("PSC_D_VEL_P").is_ok());
        assert!(Version::parse(Firmware::Px4, "2.3").unwrap_err().to_string().contains("unknown px4 version"));
        assert!(v.definition("MC_ROLLRATE_P_TOO_LONG").unwrap_err().to_string().contains("at most 16"));
        assert!(DEFINITIONS.iter().all(|d| d.name.len() <= MAX_NAME_LEN));
    }
}
