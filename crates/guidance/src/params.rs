//! The guidance parameters (MAVLink parameter protocol), over the MPC settings and the frames.
//!
//! | name | meaning | unit |
//! |---|---|---|
//! | `MPC_HORIZON` | prediction horizon `T_H` | model time |
//! | `MPC_DT` | control step `dt` | model time |
//! | `MPC_Q` | state weight `Q` | - |
//! | `MPC_R_OVER_Q` | control weight ratio `R/Q` | - |
//! | `MPC_UMAX` | thrust bound per axis | model velocity (x `FG_LEN_SCALE / FG_TIME_SCALE` for m/s) |
//! | `MPC_MODE` | 0 = SQP to convergence, 1 = real-time iteration | - |
//! | `MPC_MAX_ITER` | SQP iteration cap | - |
//! | `MPC_CORR` | on-line correction of the forecast: 0 = off, 1 = on (the estimators with their guard), 2 = bias, 3 = kalman, 4 = phase, 5 = field | - |
//! | `MPC_CORR_TAU` | the correction's time constant | model time |
//! | `FG_WP_RADIUS` | default waypoint acceptance radius | m |
//! | `FG_LEN_SCALE` | metres per model length unit (read-only) | m |
//! | `FG_TIME_SCALE` | vehicle seconds per model time unit (read-only) | s |
//!
//! A value is accepted only if the whole resulting configuration validates; otherwise the old
//! value stays and the refusal says why.
//!
//! The protocol (list, read, set -> PARAM_VALUE) is [`flowguide_mavlink::params`]'s, over
//! this table; a change is persisted ([`StateChange::Params`]) and applies at the next MPC
//! step.

use flowguide_core::estimate::CorrectionMode;
use flowguide_core::mpc::Mode;
use flowguide_mavlink::dialect::{MavMessage, MavSeverity};
use flowguide_mavlink::out::statustext;
use flowguide_mavlink::params::{self as protocol, Answer, ParamTable, SetOutcome};

use crate::config::GuidanceConfig as Config;
use crate::effect::{Effect, Push, StateChange};

/// The parameters in index order.
pub const NAMES: &[&str] = &[
    "MPC_HORIZON",
    "MPC_DT",
    "MPC_Q",
    "MPC_R_OVER_Q",
    "MPC_UMAX",
    "MPC_MODE",
    "MPC_MAX_ITER",
    "MPC_CORR",
    "MPC_CORR_TAU",
    "FG_WP_RADIUS",
    "FG_LEN_SCALE",
    "FG_TIME_SCALE",
];

/// Whether parameter `i` is read-only.
pub fn read_only(i: usize) -> bool {
    matches!(NAMES[i], "FG_LEN_SCALE" | "FG_TIME_SCALE")
}

/// The value of parameter `i` in `cfg`.
pub fn get(cfg: &Config, i: usize) -> f64 {
    match NAMES[i] {
        "MPC_HORIZON" => cfg.mpc.horizon,
        "MPC_DT" => cfg.mpc.dt,
        "MPC_Q" => cfg.mpc.q,
        "MPC_R_OVER_Q" => cfg.mpc.r_over_q,
        "MPC_UMAX" => cfg.mpc.umax,
        "MPC_MODE" => match cfg.mpc.mode {
            Mode::Sqp => 0.0,
            Mode::Rti => 1.0,
        },
        "MPC_MAX_ITER" => cfg.mpc.max_iterations as f64,
        "MPC_CORR" => CorrectionMode::PARAM
            .iter()
            .find(|(m, _)| *m == cfg.mpc.correction.mode)
            .map_or(0.0, |(_, v)| f64::from(*v)),
        "MPC_CORR_TAU" => cfg.mpc.correction.time_constant,
        "FG_WP_RADIUS" => cfg.guidance.waypoint_radius_m,
        "FG_LEN_SCALE" => cfg.frames.len_scale_m,
        "FG_TIME_SCALE" => cfg.frames.time_scale_s,
        other => unreachable!("parameter table and getter disagree on {other}"),
    }
}

/// `cfg` with parameter `i` set to `value`, or why not.
pub fn set(cfg: &Config, i: usize, value: f64) -> Result<Config, String> {
    let name = NAMES[i];
    if read_only(i) {
        return Err(format!("{name} is read-only"));
    }
    if !value.is_finite() {
        return Err(format!("{name} must be finite"));
    }
    let whole = |v: f64| -> Result<u32, String> {
        if v.fract() != 0.0 || !(0.0..=1e6).contains(&v) {
            return Err(format!("{name} must be a whole number, got {v}"));
        }
        Ok(v as u32)
    };
    let mut c = cfg.clone();
    match name {
        "MPC_HORIZON" => c.mpc.horizon = value,
        "MPC_DT" => c.mpc.dt = value,
        "MPC_Q" => c.mpc.q = value,
        "MPC_R_OVER_Q" => c.mpc.r_over_q = value,
        "MPC_UMAX" => c.mpc.umax = value,
        "MPC_MODE" => {
            c.mpc.mode = match whole(value)? {
                0 => Mode::Sqp,
                1 => Mode::Rti,
                _ => return Err("MPC_MODE must be 0 (sqp) or 1 (rti)".into()),
            }
        }
        "MPC_MAX_ITER" => c.mpc.max_iterations = whole(value)?,
        "MPC_CORR" => {
            let v = whole(value)?;
            c.mpc.correction.mode = CorrectionMode::PARAM
                .iter()
                .find(|(_, p)| u32::from(*p) == v)
                .map(|(m, _)| *m)
                .ok_or_else(|| {
                    "MPC_CORR must be 0 (off), 1 (on), 2 (bias), 3 (kalman), 4 (phase) or 5 (field)"
                        .to_string()
                })?;
        }
        "MPC_CORR_TAU" => c.mpc.correction.time_constant = value,
        "FG_WP_RADIUS" => c.guidance.waypoint_radius_m = value,
        other => unreachable!("parameter table and setter disagree on {other}"),
    }
    c.validate().map_err(|e| format!("{name}: {}", e.reason))?;
    Ok(c)
}

/// The guidance's config as the protocol's table: [`NAMES`], read by [`get`], written by
/// [`set`] (a refused value leaves the config as it was).
pub struct Table<'a>(pub &'a mut Config);

impl ParamTable for Table<'_> {
    fn names(&self) -> &'static [&'static str] {
        NAMES
    }

    fn get(&self, i: usize) -> f64 {
        get(self.0, i)
    }

    fn set(&mut self, i: usize, value: f64) -> Result<(), String> {
        *self.0 = set(self.0, i, value)?;
        Ok(())
    }
}

/// Answers a parameter message (PARAM_REQUEST_LIST, PARAM_REQUEST_READ, PARAM_SET) on `cfg`;
/// true if a parameter changed (the change is persisted before its PARAM_VALUE goes out). A
/// set of an unknown name is answered with a STATUSTEXT.
pub fn on_message<F>(cfg: &mut Config, msg: &MavMessage, out: &mut Vec<Effect<F>>) -> bool {
    let mut table = Table(cfg);
    let Some(answer) = protocol::answer(&mut table, msg) else {
        return false;
    };
    let outcome = match answer {
        Answer::Read(values) => {
            values.into_iter().for_each(|m| out.send(m));
            return false;
        }
        Answer::Set(outcome) => outcome,
    };
    let value = match msg {
        MavMessage::PARAM_SET(s) => s.param_value,
        _ => unreachable!("a set outcome answers a PARAM_SET"),
    };
    match &outcome {
        SetOutcome::Unknown(name) => out.send(statustext(
            MavSeverity::MAV_SEVERITY_WARNING,
            &format!("unknown parameter {name}"),
        )),
        SetOutcome::Taken(i) => {
            tracing::info!(param = NAMES[*i], value, "parameter set");
            out.persist(StateChange::Params(Box::new(table.0.clone())));
        }
        SetOutcome::Refused(i, why) => {
            tracing::warn!(param = NAMES[*i], value, %why, "parameter refused");
        }
    }
    protocol::replies(&table, &outcome)
        .into_iter()
        .for_each(|m| out.send(m));
    matches!(outcome, SetOutcome::Taken(_))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_reads_and_the_writable_ones_write_back() {
        let cfg = Config::default();
        for (i, name) in NAMES.iter().enumerate() {
            let v = get(&cfg, i);
            assert!(v.is_finite(), "{name}");
            match set(&cfg, i, v) {
                Ok(c) => assert!(!read_only(i) && c == cfg, "{name}"),
                Err(e) => assert!(read_only(i) && e.contains("read-only"), "{e}"),
            }
        }
    }

    #[test]
    fn bad_values_are_refused_with_a_reason() {
        let cfg = Config::default();
        let mut table_cfg = cfg.clone();
        let table = Table(&mut table_cfg);
        let index_of = |name| protocol::index_of(&table, name);
        let h = index_of("MPC_HORIZON").unwrap();
        assert!(set(&cfg, h, f64::NAN).unwrap_err().contains("finite"));
        assert!(set(&cfg, h, -1.0).unwrap_err().contains("MPC_HORIZON"));
        let m = index_of("MPC_MODE").unwrap();
        assert!(set(&cfg, m, 2.0).is_err());
        assert_eq!(set(&cfg, m, 1.0).unwrap().mpc.mode, Mode::Rti);
        assert_eq!(set(&cfg, h, 7.0).unwrap().mpc.horizon, 7.0);
    }
}
