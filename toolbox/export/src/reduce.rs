//! The EMF inner loops in PX4's and ArduPilot's controller forms, and the design that form
//! actually flies (for the residual: the specs of the idtool design beside those of its
//! reduction).
//!
//! Per attitude axis the EMF feedback is (1/L_δ)[−k_p φ − k_i∫φ − k_d p] (attitude PI, rate P
//! on the measured rate), acceleration units. The firmware cascade, an attitude P (rate
//! setpoint p_sp = R·e_φ) around a rate PI in the parallel form (K = 1), flies
//! u = P(p_sp − p) + I∫(p_sp − p) in normalised torque; in acceleration units with the
//! authority a (actuator rad per unit torque) the feedback is
//! −(P R + I)aL_δ φ − I R aL_δ ∫φ − P aL_δ p. It equals the EMF's exactly when
//! P aL_δ = k_d, I R aL_δ = k_i and P R + I = k_p/(aL_δ), i.e. k_d R² − k_p R + k_i = 0:
//! R = (k_p + √(k_p² − 4k_d k_i))/(2k_d), real when k_p² ≥ 4k_d k_i. Otherwise R = k_p/(2k_d)
//! and the attitude gain flown is k_d R + k_i/R (reported). Yaw: the rate P and the heading
//! (attitude) P reproduce k_p and k_i exactly with the rate I = 0. Heave: PX4's MPC_Z_VEL_P_ACC /
//! MPC_Z_VEL_I_ACC and ArduPilot's PSC_VELZ_P/I are in acceleration units already. What the
//! firmware forms lack is the command path: no command model and no inverse-model
//! feedforward (the setpoint enters through the attitude P and the integrals), which is the
//! residual.

use crate::error::{ExportError, numeric};
use crate::firmware::{Firmware, Version};
use crate::table::{Parameter, Source};
use idtool_control::emf::{Emf, EmfPlant, Loops, PlantDerivatives};
use idtool_lti::Tf;
use idtool_lti::diagram::{Block, Diagram};
use nalgebra::DMatrix;
use serde::Serialize;
use std::collections::BTreeMap;

/// What the reduction did to one axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisReduction {
    /// `roll`, `pitch`, `yaw`, `heave`.
    pub axis: String,
    /// Whether the feedback is reproduced exactly.
    pub exact_feedback: bool,
    /// The outer (attitude) P: R (1/s).
    pub outer_p: f64,
    /// The attitude gain the reduction flies in place of k_p (equal to k_p when exact).
    pub kp_flown: f64,
    /// Note.
    pub note: String,
}

/// A reduction: the firmware's parameters and the diagram its form flies.
#[derive(Debug, Clone)]
pub struct Reduction {
    /// Parameters with metadata and provenance.
    pub parameters: Vec<Parameter>,
    /// The continuous diagram of the firmware form (same signals as the EMF's).
    pub diagram: Diagram,
    /// Per axis.
    pub axes: Vec<AxisReduction>,
}

struct Names {
    rate_p: &'static str,
    rate_i: &'static str,
    rate_d: &'static str,
    rate_ff: &'static str,
    rate_k: Option<&'static str>,
    angle_p: &'static str,
}

fn names(fw: Firmware, axis: &str, version: &Version) -> Names {
    match (fw, axis) {
        (Firmware::Px4, "roll") => Names {
            rate_p: "MC_ROLLRATE_P",
            rate_i: "MC_ROLLRATE_I",
            rate_d: "MC_ROLLRATE_D",
            rate_ff: "MC_ROLLRATE_FF",
            rate_k: Some("MC_ROLLRATE_K"),
            angle_p: "MC_ROLL_P",
        },
        (Firmware::Px4, "pitch") => Names {
            rate_p: "MC_PITCHRATE_P",
            rate_i: "MC_PITCHRATE_I",
            rate_d: "MC_PITCHRATE_D",
            rate_ff: "MC_PITCHRATE_FF",
            rate_k: Some("MC_PITCHRATE_K"),
            angle_p: "MC_PITCH_P",
        },
        (Firmware::Px4, "yaw") => Names {
            rate_p: "MC_YAWRATE_P",
            rate_i: "MC_YAWRATE_I",
            rate_d: "MC_YAWRATE_D",
            rate_ff: "MC_YAWRATE_FF",
            rate_k: Some("MC_YAWRATE_K"),
            angle_p: "MC_YAW_P",
        },
        (Firmware::Px4, _) => Names { rate_p: "MPC_Z_VEL_P_ACC", rate_i: "MPC_Z_VEL_I_ACC", rate_d: "", rate_ff: "", rate_k: None, angle_p: "" },
        (Firmware::ArduPilot, "roll") => Names {
            rate_p: "ATC_RAT_RLL_P",
            rate_i: "ATC_RAT_RLL_I",
            rate_d: "ATC_RAT_RLL_D",
            rate_ff: "ATC_RAT_RLL_FF",
            rate_k: None,
            angle_p: "ATC_ANG_RLL_P",
        },
        (Firmware::ArduPilot, "pitch") => Names {
            rate_p: "ATC_RAT_PIT_P",
            rate_i: "ATC_RAT_PIT_I",
            rate_d: "ATC_RAT_PIT_D",
            rate_ff: "ATC_RAT_PIT_FF",
            rate_k: None,
            angle_p: "ATC_ANG_PIT_P",
        },
        (Firmware::ArduPilot, "yaw") => Names {
            rate_p: "ATC_RAT_YAW_P",
            rate_i: "ATC_RAT_YAW_I",
            rate_d: "ATC_RAT_YAW_D",
            rate_ff: "ATC_RAT_YAW_FF",
            rate_k: None,
            angle_p: "ATC_ANG_YAW_P",
        },
        (Firmware::ArduPilot, _) if version.number >= (4, 7) => {
            Names { rate_p: "PSC_D_VEL_P", rate_i: "PSC_D_VEL_I", rate_d: "", rate_ff: "", rate_k: None, angle_p: "" }
        }
        (Firmware::ArduPilot, _) => Names { rate_p: "PSC_VELZ_P", rate_i: "PSC_VELZ_I", rate_d: "", rate_ff: "", rate_k: None, angle_p: "" },
    }
}

fn gain_block(name: &str, input: &str, output: &str, k: f64) -> Result<Block, ExportError> {
    Block::gain(name, &[input], &[output], DMatrix::from_element(1, 1, k)).map_err(numeric)
}

/// The reduction of `emf` at design `x` on `plant` to `version`'s firmware. `authority_rad`:
/// actuator command (rad) per unit of normalised output, per axis input θ0, θ1s, θ1c, θ0d.
pub fn reduce(emf: &Emf, plant: &EmfPlant, x: &[f64], version: &Version, authority_rad: [f64; 4]) -> Result<Reduction, ExportError> {
    let values: BTreeMap<String, f64> = emf.values(x).into_iter().map(|(n, _, v)| (n, v)).collect();
    let get = |axis: &str, f: &str| -> f64 {
        let own = format!("{axis}.{f}");
        *values.get(&own).or_else(|| values.get(&format!("roll.{f}"))).expect("the EMF lists every axis value")
    };
    let der = PlantDerivatives::of(&plant.ss).map_err(numeric)?;
    let base = emf.diagram(plant, x, Loops::Inner).map_err(numeric)?;
    let mut replace: BTreeMap<String, Block> = BTreeMap::new();
    let mut parameters = Vec::new();
    let mut axes = Vec::new();
    let fw = version.firmware;
    let form_rate = match fw {
        Firmware::Px4 => "px4-mc-rate-parallel (K = 1)",
        Firmware::ArduPilot => "ardupilot-ac_pid",
    };
    let mut push = |name: &str, value: f64, tuned: &[&str], conversion: String, description: &str, form: &str| -> Result<(), ExportError> {
        let d = version.definition(name)?;
        parameters.push(Parameter {
            name: name.into(),
            ty: d.ty,
            value,
            default: Some(d.default),
            min: d.min,
            max: d.max,
            unit: d.unit.into(),
            description: description.into(),
            form: form.into(),
            source: Source { tuned: tuned.iter().map(|s| s.to_string()).collect(), conversion },
            table: Vec::new(),
        });
        Ok(())
    };
    for (axis, angle, sens, auth) in [("roll", "phi", der.l_delta, authority_rad[1]), ("pitch", "theta", der.m_delta, authority_rad[2])] {
        let (kp, ki, kd) = (get(axis, "kp"), get(axis, "ki"), get(axis, "kd"));
        let scale = sens.abs() * auth;
        let disc = kp * kp - 4.0 * kd * ki;
        let (r, exact) = if disc >= 0.0 { ((kp + disc.sqrt()) / (2.0 * kd), true) } else { (kp / (2.0 * kd), false) };
        let (p, i) = (kd / scale, ki / (r * scale));
        let kp_flown = kd * r + if ki > 0.0 { ki / r } else { 0.0 };
        let n = names(fw, axis, version);
        let t = |f: &str| format!("{}.{f}", if values.contains_key(&format!("{axis}.kp")) { axis } else { "roll" });
        let (tkp, tki, tkd) = (t("kp"), t("ki"), t("kd"));
        push(
            n.angle_p,
            r,
            &[&tkp, &tki, &tkd],
            "R = (k_p + sqrt(k_p^2 - 4 k_d k_i))/(2 k_d)".into(),
            "attitude P: rate setpoint per attitude error",
            "attitude-p",
        )?;
        push(n.rate_p, p, &[&tkd], format!("k_d/(|L_delta| a), |L_delta| = {:.6} rad/s^2 per rad, a = {auth:.6} rad", sens.abs()), "rate P", form_rate)?;
        push(n.rate_i, i, &[&tki, &tkp, &tkd], "k_i/(R |L_delta| a)".into(), "rate I", form_rate)?;
        push(n.rate_d, 0.0, &[], "0: the EMF has no rate-derivative term".into(), "rate D", form_rate)?;
        push(n.rate_ff, 0.0, &[], "0: the command path has no rate feedforward".into(), "rate FF", form_rate)?;
        if let Some(k) = n.rate_k {
            push(k, 1.0, &[], "1: parallel form".into(), "rate-controller gain", form_rate)?;
        }
        // The form flown: no command model, the setpoint through the P and the integral.
        replace.insert(format!("{axis}_command_model"), gain_block(&format!("{axis}_command_model"), &format!("{angle}_cmd"), &format!("{axis}_model0"), 1.0)?);
        replace.insert(
            format!("{axis}_command_model_rate"),
            gain_block(&format!("{axis}_command_model_rate"), &format!("{angle}_cmd"), &format!("{axis}_model_rate0"), 0.0)?,
        );
        let ff = if ki > 0.0 { -ki / r } else { 0.0 };
        replace.insert(format!("{axis}_inverse_model"), gain_block(&format!("{axis}_inverse_model"), &format!("{angle}_cmd"), &format!("{axis}_ff"), ff)?);
        replace
            .insert(format!("{axis}_sync"), Block::delay(&format!("{axis}_sync"), &format!("{axis}_model0"), &format!("{angle}_model"), 0.0).map_err(numeric)?);
        let rate = if axis == "roll" { "p" } else { "q" };
        replace.insert(
            format!("{axis}_sync_rate"),
            Block::delay(&format!("{axis}_sync_rate"), &format!("{axis}_model_rate0"), &format!("{rate}_model"), 0.0).map_err(numeric)?,
        );
        if !exact {
            let pi = Tf::new(vec![kp_flown, ki], vec![1.0, 0.0]).map_err(numeric)?;
            let name = format!("{axis}_attitude_pi");
            replace.insert(name.clone(), Block::tf(&name, &format!("{axis}_error"), &format!("{axis}_pi"), &pi).map_err(numeric)?);
        }
        let note =
            if exact { "feedback reproduced exactly".into() } else { format!("k_p^2 < 4 k_d k_i: attitude gain flown {kp_flown:.4} instead of {kp:.4}") };
        axes.push(AxisReduction { axis: axis.into(), exact_feedback: exact, outer_p: r, kp_flown, note });
    }
    // Yaw: rate P k_p, heading P k_i/k_p, rate I 0; the heading setpoint integrates the command.
    let (kp, ki) = (get("yaw", "kp"), get("yaw", "ki"));
    let scale = der.n_delta.abs() * authority_rad[3];
    let n = names(fw, "yaw", version);
    push(n.angle_p, ki / kp, &["yaw.ki", "yaw.kp"], "k_i/k_p".into(), "heading P: yaw-rate setpoint per heading error", "attitude-p")?;
    push(
        n.rate_p,
        kp / scale,
        &["yaw.kp"],
        format!("k_p/(|N_delta| a), |N_delta| = {:.6}, a = {:.6} rad", der.n_delta.abs(), authority_rad[3]),
        "yaw rate P",
        form_rate,
    )?;
    push(n.rate_i, 0.0, &[], "0: the heading P carries the EMF's integral".into(), "yaw rate I", form_rate)?;
    push(n.rate_d, 0.0, &[], "0".into(), "yaw rate D", form_rate)?;
    push(n.rate_ff, 0.0, &[], "0".into(), "yaw rate FF", form_rate)?;
    if let Some(k) = n.rate_k {
        push(k, 1.0, &[], "1: parallel form".into(), "yaw rate-controller gain", form_rate)?;
    }
    replace.insert("yaw_command_model".into(), gain_block("yaw_command_model", "r_cmd", "yaw_model0", 1.0)?);
    replace.insert("yaw_inverse_model".into(), gain_block("yaw_inverse_model", "r_cmd", "yaw_ff", 0.0)?);
    replace.insert("yaw_sync".into(), Block::delay("yaw_sync", "yaw_model0", "r_model", 0.0).map_err(numeric)?);
    replace.insert(
        "yaw_heading_model".into(),
        Block::tf("yaw_heading_model", "r_cmd", "yaw_heading_model0", &Tf::new(vec![1.0], vec![1.0, 0.0]).map_err(numeric)?).map_err(numeric)?,
    );
    replace.insert("yaw_heading_sync".into(), Block::delay("yaw_heading_sync", "yaw_heading_model0", "psi_model", 0.0).map_err(numeric)?);
    axes.push(AxisReduction { axis: "yaw".into(), exact_feedback: true, outer_p: ki / kp, kp_flown: kp, note: "feedback reproduced exactly".into() });
    // Heave: velocity PI in acceleration units.
    let (kp, ki) = (get("heave", "kp"), get("heave", "ki"));
    let n = names(fw, "heave", version);
    push(n.rate_p, kp, &["heave.kp"], "k_p (m/s^2 per m/s)".into(), "vertical velocity P", "velocity-pi-acceleration")?;
    push(n.rate_i, ki, &["heave.ki"], "k_i (m/s^2 per m)".into(), "vertical velocity I", "velocity-pi-acceleration")?;
    replace.insert("heave_command_model".into(), gain_block("heave_command_model", "w_cmd", "heave_model0", 1.0)?);
    replace.insert("heave_inverse_model".into(), gain_block("heave_inverse_model", "w_cmd", "heave_ff", 0.0)?);
    replace.insert("heave_sync".into(), Block::delay("heave_sync", "heave_model0", "w_model", 0.0).map_err(numeric)?);
    axes.push(AxisReduction { axis: "heave".into(), exact_feedback: true, outer_p: 0.0, kp_flown: kp, note: "feedback reproduced exactly".into() });

    let blocks: Vec<Block> = base.blocks().iter().map(|b| replace.remove(&b.name).unwrap_or_else(|| b.clone())).collect();
    if let Some(name) = replace.keys().next() {
        return Err(numeric(format!("reduction: the EMF diagram has no block '{name}' (controller layout changed?)")));
    }
    let diagram = Diagram::new(blocks, base.external_inputs().to_vec(), base.outputs().to_vec()).map_err(numeric)?;
    Ok(Reduction { parameters, diagram, axes })
}
