//! When position reports come slower than the MPC step, the guidance plans on its own
//! schedule: each step from the state predicted since the last report, the setpoint re-sent
//! between reports so the vehicle's setpoint timeout never trips, and, when reports stop
//! altogether, the thrust stopped after `guidance.predict_max_s` until they come back.
//!
//! The vehicle here drifts in the forecast itself (a perfect model) at real time (wall =
//! vehicle seconds), holding the last setpoint it received; the guidance hears a heartbeat a
//! second and its timer ten times a second, as `flowguide guide` does.

mod common;

use common::{
    from_gcs, from_vehicle, heartbeat_armed_guided, loiter_item, mission_count, mission_start,
    position_report,
};
use flowguide_config::Config;
use flowguide_core::dynamics::step;
use flowguide_core::flow::Vec2;
use flowguide_core::frames::Ned;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::out::text_of;
use flowguide_mavlink::MavMessage;

/// The simulation's step, also the guidance's timer period (vehicle = wall ms).
const TICK_MS: u32 = 100;
/// Position reports every this many ticks while reports are slow: 40 s, five MPC steps of
/// 8 s at the default frames.
const SLOW_EVERY: u32 = 400;
/// The vehicle's setpoint timeout (ArduPilot's GUID_TIMEOUT, vehicle s): no gap between two
/// setpoints may reach it.
const SETPOINT_TIMEOUT_S: f64 = 3.0;
/// How far (m) a planned-from-prediction step's distance to the goal (GOAL_DIST, the plan's
/// first state) may be from the vehicle's true distance at that instant (measured: 5.8e-6).
/// The prediction integrates the same flow with the MPC's substeps, the vehicle with a 0.1 s
/// RK4, and positions travel as f32 metres.
const PREDICT_TOL_M: f64 = 1e-3;

type G = Inline<flowguide_core::flow::Flow>;

/// What the vehicle side saw: every message the guidance sent, with its vehicle time (s).
struct Flight {
    sent: Vec<(f64, MavMessage)>,
    /// The vehicle's true position at each tick (vehicle ms).
    track: Vec<(u32, Vec2)>,
    g: G,
}

/// Flies `ticks` ticks; `report(k)` says whether tick `k` has a position report.
fn fly(cfg: &Config, ticks: u32, report: impl Fn(u32) -> bool) -> Flight {
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    g.on_frame(&from_gcs(mission_count(1)), 0.0);
    g.on_frame(&from_gcs(loiter_item(0, 500_000, 500_000)), 0.0);
    g.on_frame(&from_gcs(mission_start()), 0.0);
    let flow = cfg.flow.model().unwrap().clone();
    let h = cfg.frames.model_time(TICK_MS as f64 / 1000.0) - cfg.frames.model_time(0.0);
    let (mut p, mut u) = ([1.0, 0.5], [0.0, 0.0]);
    let mut f = Flight {
        sent: Vec::new(),
        track: Vec::new(),
        g,
    };
    for k in 0..ticks {
        let ms = k * TICK_MS;
        let now = ms as f64 / 1000.0;
        f.track.push((ms, p));
        let mut out = Vec::new();
        if ms.is_multiple_of(1000) {
            out.extend(f.g.on_frame(&from_vehicle(heartbeat_armed_guided()), now));
        }
        if report(k) {
            out.extend(f.g.on_frame(&from_vehicle(position_report(&cfg.frames, p, ms)), now));
        }
        out.extend(f.g.on_timer(now));
        for m in out {
            if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = &m {
                u = cfg.frames.ned_velocity_to_model(Ned {
                    north: s.vx as f64,
                    east: s.vy as f64,
                });
            }
            f.sent.push((now, m));
        }
        p = step(&flow, p, u, cfg.frames.model_time(now), h, 1);
    }
    f
}

fn named(f: &Flight, name: &str) -> Vec<(u32, f64)> {
    f.sent
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::NAMED_VALUE_FLOAT(v) if text_of(&v.name[..]) == name => {
                Some((v.time_boot_ms, v.value as f64))
            }
            _ => None,
        })
        .collect()
}

fn setpoint_times(f: &Flight, from_s: f64, to_s: f64) -> Vec<f64> {
    f.sent
        .iter()
        .filter(|(t, m)| {
            matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(_)) && (from_s..to_s).contains(t)
        })
        .map(|(t, _)| *t)
        .collect()
}

/// 5 Hz reports for the first 40 s (the guidance learns the vehicle's clock), then one every
/// 40 s until 640 s.
fn slow(k: u32) -> bool {
    if k < 400 {
        k.is_multiple_of(2)
    } else {
        k.is_multiple_of(SLOW_EVERY)
    }
}

#[test]
fn slow_reports_every_step_is_planned_from_a_prediction_and_setpoints_keep_flowing() {
    let cfg = Config::default();
    let f = fly(&cfg, 6400, slow);
    let step_s = cfg.mpc.dt * cfg.frames.time_scale_s;
    let stats = f.g.stats();
    // 600 s of slow reports: 75 steps, of which the 15 reports carry one each.
    let slow_span_s = 600.0;
    let steps = (slow_span_s / step_s).round() as u64;
    let reports = (slow_span_s / (SLOW_EVERY as f64 * TICK_MS as f64 / 1000.0)) as u64;
    assert!(
        stats.predicted_steps >= steps - reports - 1,
        "{stats:?}: {steps} steps, {reports} reports"
    );
    // Every step of the slow part was planned: the plans' reports (MPC_J) come a step apart.
    let plans: Vec<u32> = named(&f, "MPC_J")
        .into_iter()
        .map(|(ms, _)| ms)
        .filter(|&ms| ms >= 41_000)
        .collect();
    let widest = plans
        .windows(2)
        .map(|w| (w[1] - w[0]) as f64 / 1000.0)
        .fold(0.0, f64::max);
    assert!(
        widest < step_s + 1.0,
        "plans {widest} s apart at most, a step is {step_s} s: {plans:?}"
    );
    // The vehicle is never left without a setpoint for its timeout.
    let sp = setpoint_times(&f, 1.0, 640.0);
    let gap = sp.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(gap < SETPOINT_TIMEOUT_S, "setpoints {gap} s apart");
    // Each predicted plan started where the vehicle really was.
    let goal = cfg.frames.model_to_ned([0.5, 0.5]);
    let mut checked = 0;
    for (ms, dist) in named(&f, "GOAL_DIST") {
        if ms < 41_000 || ms.is_multiple_of(SLOW_EVERY * TICK_MS) {
            continue; // a report's own plan
        }
        let (_, p) = f.track[(ms / TICK_MS) as usize];
        let n = cfg.frames.model_to_ned(p);
        let truth = (n.north - goal.north).hypot(n.east - goal.east);
        assert!(
            (dist - truth).abs() < PREDICT_TOL_M,
            "at {ms} ms: planned from {dist} m off the goal, truly {truth} m"
        );
        checked += 1;
    }
    assert!(checked as u64 >= steps - reports - 1, "{checked}");
    assert_eq!(stats.report_stops, 0);
}

#[test]
fn reports_that_stop_stop_the_thrust_after_predict_max_s_and_planning_resumes() {
    let cfg = Config::default();
    let max_s = cfg.guidance.predict_max_s;
    // 5 Hz for 40 s, none from 40 s to 200 s, 5 Hz again from 200 s to 240 s.
    let f = fly(&cfg, 2400, |k| {
        k.is_multiple_of(2) && !(400..2000).contains(&k)
    });
    assert_eq!(f.g.stats().report_stops, 1, "{:?}", f.g.stats());
    let said = f.sent.iter().find_map(|(t, m)| match m {
        MavMessage::STATUSTEXT(s) if text_of(&s.text[..]).contains("thrust stopped") => Some(*t),
        _ => None,
    });
    let said = said.expect("the guidance says it stopped the thrust");
    // The last report came at 39.8 s; the stop comes predict_max_s later (a timer tick late).
    assert!(
        (said - (39.8 + max_s)).abs() <= 0.2,
        "stopped at {said} s, expected {} s",
        39.8 + max_s
    );
    let zero = f.sent.iter().any(|(t, m)| {
        matches!(m, MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) if s.vx == 0.0 && s.vy == 0.0)
            && *t == said
    });
    assert!(zero, "a zero setpoint goes with it");
    // Nothing is planned or re-sent until reports come back, then planning resumes.
    assert!(setpoint_times(&f, said + 0.05, 200.0).is_empty());
    assert!(named(&f, "MPC_J").iter().any(|&(ms, _)| ms >= 200_000));
}

#[test]
fn with_predictions_off_steps_wait_for_their_reports() {
    let mut cfg = Config::default();
    cfg.guidance.predict_max_s = 0.0;
    let f = fly(&cfg, 2400, slow);
    assert_eq!(f.g.stats().predicted_steps, 0);
    // Past 40 s, plans only at the reports (every 40 s: at 80, 120, 160 and 200 s), and at
    // each of them.
    let late: Vec<u32> = named(&f, "MPC_J")
        .into_iter()
        .map(|(ms, _)| ms)
        .filter(|&ms| ms >= 41_000)
        .collect();
    for &ms in &late {
        assert!(ms.is_multiple_of(SLOW_EVERY * TICK_MS), "{ms}");
    }
    assert_eq!(late.len() as u32, (2400 - 400) / SLOW_EVERY - 1, "{late:?}");
}
