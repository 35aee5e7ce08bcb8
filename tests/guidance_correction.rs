//! The guidance learns its forecast's error on a vehicle: switched on by a parameter
//! (MPC_CORR = 2, the filtered bias), it measures from the position reports of a vehicle drifting in the
//! forecast plus a uniform current that current, reports it (NAMED_VALUE_FLOAT CORR_N /
//! CORR_E), and a NaN or teleported position report does not move the estimate.

mod common;

use common::{
    from_gcs, from_vehicle, heartbeat_armed_guided, loiter_item, mission_count, mission_start,
    param_set, position_report,
};
use flowguide_config::Config;
use flowguide_core::dynamics::step;
use flowguide_core::estimate::Corrected;
use flowguide_core::flow::{Flow, Vec2};
use flowguide_core::frames::Ned;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::out::text_of;
use flowguide_mavlink::MavMessage;

/// The current the forecast misses (model velocity): at the default frames (100 m and 80 s
/// per model unit) 0.031 m/s east and 0.016 m/s south.
const MISSED: Vec2 = [0.025, -0.0125];
/// How close the estimate must come to `MISSED` (model velocity): 0.04 % of its size
/// (measured: 8.9e-8). Not exact: the guidance predicts each step with the MPC's one RK4 step
/// where this test's vehicle takes one per report, and positions travel as f32 metres.
const BIAS_TOL: f64 = 1e-5;
/// How close the last reported CORR_N / CORR_E (m/s) must be to the missed current, relative.
const REPORT_REL_TOL: f64 = 0.05;
/// Position reports per vehicle second.
const REPORT_HZ: u32 = 5;

type G = Inline<Flow>;

/// A guidance keeping station at model (0.5, 0.5) with correction switched on over MAVLink.
fn guidance(cfg: &Config) -> G {
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    let send = |g: &mut G, m: MavMessage| g.on_frame(&from_gcs(m), 0.0);
    let out = send(&mut g, param_set("MPC_CORR", 2.0));
    assert!(
        out.iter().any(|m| matches!(m, MavMessage::PARAM_VALUE(v)
            if text_of(&v.param_id[..]) == "MPC_CORR" && v.param_value == 2.0)),
        "{out:?}"
    );
    send(&mut g, mission_count(1));
    send(&mut g, loiter_item(0, 500_000, 500_000));
    send(&mut g, mission_start());
    g.on_frame(&from_vehicle(heartbeat_armed_guided()), 0.0);
    g
}

/// Flies the vehicle for `seconds` of vehicle time from `*ms` in the gyre plus `MISSED`,
/// holding the guidance's latest setpoint: the guidance's answers.
fn fly(g: &mut G, cfg: &Config, p: &mut Vec2, ms: &mut u32, seconds: u32) -> Vec<MavMessage> {
    let gyre = cfg.flow.model().unwrap();
    let truth = Corrected::uniform(gyre, MISSED);
    let h_ms = 1000 / REPORT_HZ;
    let h = cfg.frames.model_time(h_ms as f64 / 1000.0) - cfg.frames.model_time(0.0);
    let mut u = [0.0, 0.0];
    let mut all = Vec::new();
    for _ in 0..seconds * REPORT_HZ {
        let out = g.on_frame(&from_vehicle(position_report(&cfg.frames, *p, *ms)), 0.0);
        for m in &out {
            if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) = m {
                u = cfg.frames.ned_velocity_to_model(Ned {
                    north: s.vx as f64,
                    east: s.vy as f64,
                });
            }
        }
        all.extend(out);
        let t = cfg.frames.model_time(*ms as f64 / 1000.0);
        *p = step(&truth, *p, u, t, h, 1);
        *ms += h_ms;
    }
    all
}

fn named(out: &[MavMessage], name: &str) -> Vec<f32> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::NAMED_VALUE_FLOAT(v) if text_of(&v.name[..]) == name => Some(v.value),
            _ => None,
        })
        .collect()
}

#[test]
fn the_guidance_learns_a_missed_current_from_position_reports() {
    let cfg = Config::default();
    let mut g = guidance(&cfg);
    let (mut p, mut ms) = ([1.0, 0.5], 10_000u32);
    // 20 model times (1600 vehicle s): 80 time constants of the default filter.
    let out = fly(&mut g, &cfg, &mut p, &mut ms, 1600);
    let report = g.stats().correction.expect("MPC_CORR = 2 turned it on");
    let b = report.bias;
    let err = (b[0] - MISSED[0]).hypot(b[1] - MISSED[1]);
    assert!(
        err < BIAS_TOL,
        "estimate {b:?} against {MISSED:?}: off by {err}"
    );
    assert_eq!(report.rejected, 0);
    // Reported in m/s, NED, with the solves.
    let (n, e) = (named(&out, "CORR_N"), named(&out, "CORR_E"));
    assert!(!n.is_empty() && n.len() == e.len());
    let last = (*n.last().unwrap() as f64, *e.last().unwrap() as f64);
    let missed = cfg.frames.model_velocity_to_ned(MISSED);
    assert!(
        (last.0 - missed.north).abs() < REPORT_REL_TOL * missed.north.abs()
            && (last.1 - missed.east).abs() < REPORT_REL_TOL * missed.east.abs(),
        "reported {last:?} against {missed:?}"
    );

    // A NaN report and a teleport are rejected; the estimate stays. (An observation spans a
    // control step, dt T_s = 8 s: the teleport is reported a step after the anchor.)
    let before = g.stats().correction.unwrap();
    g.on_frame(
        &from_vehicle(position_report(&cfg.frames, [f64::NAN, 0.5], ms)),
        0.0,
    );
    ms += 200;
    g.on_frame(&from_vehicle(position_report(&cfg.frames, p, ms)), 0.0);
    ms += 8000;
    g.on_frame(
        &from_vehicle(position_report(&cfg.frames, [p[0] + 1.0, p[1]], ms)),
        0.0,
    );
    let after = g.stats().correction.unwrap();
    assert_eq!(after.bias, before.bias);
    assert_eq!(after.rejected, before.rejected + 2);
}

#[test]
fn switched_off_it_reports_nothing_and_plans_in_the_forecast() {
    let cfg = Config::default();
    let mut g = guidance(&cfg);
    let (mut p, mut ms) = ([1.0, 0.5], 10_000u32);
    fly(&mut g, &cfg, &mut p, &mut ms, 400);
    assert!(g.stats().correction.is_some());
    g.on_frame(&from_gcs(param_set("MPC_CORR", 0.0)), 0.0);
    let out = fly(&mut g, &cfg, &mut p, &mut ms, 100);
    assert!(g.stats().correction.is_none());
    assert!(
        named(&out, "CORR_N").is_empty(),
        "no estimate is reported when off"
    );
    assert!(named(&out, "MPC_J").len() > 5, "it still plans");
}
