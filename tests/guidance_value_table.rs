//! The MAVLink guidance with `[mpc.terminal] kind = "value"`: it asks its runner for the value
//! table of the goal in force, plans with it once it is there, and reports with each solve
//! what the table predicts the vehicle will pay beyond holding station at the goal
//! (NAMED_VALUE_FLOAT TOGO_J / TOGO_E, model units); a new goal gets a table of its own.

mod common;

use common::{
    from_gcs, from_vehicle, heartbeat_armed_guided, loiter_item, mission_count, mission_start,
    position_report,
};
use flowguide_config::Config;
use flowguide_core::flow::Vec2;
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{NoClock, TerminalKind, ValueKey};
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::out::text_of;
use flowguide_mavlink::MavMessage;

/// NAMED_VALUE_FLOAT carries an f32; the report's position travels as f32 metres.
const REPORT_REL_TOL: f64 = 1e-5;
/// Position reports per vehicle second.
const REPORT_HZ: u32 = 5;

fn config() -> Config {
    let mut cfg = Config::default();
    cfg.mpc.horizon = 2.0;
    cfg.mpc.terminal.kind = TerminalKind::Value;
    cfg.mpc.terminal.cells = 16;
    cfg
}

/// A guidance flying a loiter at the model point `(x, y)` (items in LOCAL_NED x 1e4).
fn guidance(cfg: &Config, at: Vec2) -> Inline<flowguide_core::flow::Flow> {
    let model = cfg.flow.model().unwrap().clone();
    let mut g = Inline::new(
        Guidance::new(model.clone(), &cfg.guidance_config()).with_value_tables(model),
        None,
        NoClock,
    );
    let to_wire = |v: f64| (v * cfg.frames.len_scale_m * 1e4).round() as i32;
    g.on_frame(&from_gcs(mission_count(1)), 0.0);
    g.on_frame(
        &from_gcs(loiter_item(0, to_wire(at[1]), to_wire(at[0]))),
        0.0,
    );
    g.on_frame(&from_gcs(mission_start()), 0.0);
    g.on_frame(&from_vehicle(heartbeat_armed_guided()), 0.0);
    g
}

fn named(out: &[MavMessage], name: &str) -> Vec<f64> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::NAMED_VALUE_FLOAT(v) if text_of(&v.name[..]) == name => {
                Some(v.value as f64)
            }
            _ => None,
        })
        .collect()
}

#[test]
fn the_guidance_plans_with_the_goals_table_and_reports_its_prediction() {
    let cfg = config();
    let goal = [0.5, 0.5];
    let mut g = guidance(&cfg, goal);
    let model = cfg.flow.model().unwrap();
    let table = build(ValueKey::new(model, &cfg.mpc, goal), &mut |_, _| {}).unwrap();
    let p = [1.2, 0.7];
    let step_ms = (cfg.mpc.dt * cfg.frames.time_scale_s * 1e3).round() as u32;
    let h_ms = 1000 / REPORT_HZ;
    let (mut solves, mut reported) = (0, 0);
    let mut ms = 10_000u32;
    // The vehicle held in place: every solve plans from the same point, at later times.
    while solves < 4 {
        let out = g.on_frame(&from_vehicle(position_report(&cfg.frames, p, ms)), 0.0);
        let planned = !named(&out, "MPC_MS").is_empty();
        let (j, e) = (named(&out, "TOGO_J"), named(&out, "TOGO_E"));
        if planned {
            if solves == 0 {
                // The table was asked for with the first solve, which planned without it.
                assert!(j.is_empty() && e.is_empty(), "{out:?}");
            } else {
                assert_eq!((j.len(), e.len()), (1, 1), "{out:?}");
                let t = cfg.frames.model_time(ms as f64 / 1000.0);
                let want = table.over_holding(p, t);
                assert!(
                    (j[0] - want.cost).abs() <= REPORT_REL_TOL * want.cost.abs().max(1.0),
                    "TOGO_J {} against {}",
                    j[0],
                    want.cost
                );
                assert!(
                    (e[0] - want.energy).abs() <= REPORT_REL_TOL * want.energy.abs().max(1.0),
                    "TOGO_E {} against {}",
                    e[0],
                    want.energy
                );
                reported += 1;
            }
            solves += 1;
        }
        ms += h_ms;
        assert!(
            ms < 10_000 + 20 * step_ms,
            "fewer than 4 solves in 20 steps"
        );
    }
    assert_eq!(reported, 3);
}

#[test]
fn a_table_that_cannot_be_built_leaves_the_guidance_planning_without() {
    let mut cfg = config();
    // The double gyre's period 10 is not a whole number of steps of 0.3.
    cfg.mpc.dt = 0.3;
    let mut g = guidance(&cfg, [0.5, 0.5]);
    let mut ms = 10_000u32;
    let (mut solves, mut warned) = (0, false);
    while solves < 3 {
        let out = g.on_frame(
            &from_vehicle(position_report(&cfg.frames, [1.2, 0.7], ms)),
            0.0,
        );
        warned |= out.iter().any(|m| {
            matches!(m, MavMessage::STATUSTEXT(s)
            if text_of(&s.text[..]).contains("no value table"))
        });
        assert!(named(&out, "TOGO_J").is_empty());
        solves += named(&out, "MPC_MS").len();
        ms += 200;
        assert!(ms < 200_000, "the guidance stopped planning");
    }
    assert!(warned, "the ground station was told");
}
