//! The vehicle navigates by itself, as ArduPilot Rover: AUTO flies the stored mission straight
//! at each point at WP_SPEED, arrives within WP_RADIUS, keeps station in loiters and ignores
//! the current; GUIDED drives to position targets from every client's form (SET_POSITION_TARGET_*,
//! DO_REPOSITION, MISSION_ITEM current = 2); NAV_GUIDED_ENABLE hands the steering to a
//! companion; RTL goes home. Driven without sockets ([`common::bench`]).

mod common;

use common::bench::{on_link, still_water, texts, Bench};
use flowguide_config::Config;
use flowguide_core::flow::FlowField;
use flowguide_core::frames::Ned;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;
use flowguide_mission::MissionItem;
use flowguide_vehicle::outbox::Out;

/// Vehicle-time resolution of an arrival: one physics step, and then some.
const STEP_TOL_S: f64 = 0.05;
/// Metres: what 1e-7 degree rounding leaves.
const E7_TOL_M: f64 = 0.05;

/// Boots at model (1.0, 0.5): LOCAL_NED 50 m north, 100 m east.
fn config(still: bool) -> Config {
    let mut c = Config::default();
    c.scenario.start = [1.0, 0.5];
    if still {
        c = still_water(c);
    }
    c
}

#[allow(deprecated)]
fn item(cfg: &Config, cmd: MavCmd, p: [f64; 2], p1: f32, p2: f32) -> MissionItem {
    let (lat, lon) = cfg.frames.model_to_global(p);
    let d = MISSION_ITEM_INT_DATA {
        command: cmd,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        param1: p1,
        param2: p2,
        ..Default::default()
    };
    let geo = flowguide_mission::Geo {
        frames: &cfg.frames,
        domain: cfg.flow.model().unwrap().domain(),
    };
    MissionItem::from_int(&d, &geo).expect("a valid item")
}

fn reached(seq: u16) -> impl Fn(&Out) -> bool {
    move |o| matches!(&o.msg, MavMessage::MISSION_ITEM_REACHED(r) if r.seq == seq)
}

fn speed(b: &Bench) -> f64 {
    let u = b.ap.v.boat.frames.model_velocity_to_ned(b.ap.v.thrust());
    u.north.hypot(u.east)
}

#[test]
fn auto_refuses_without_a_mission() {
    let mut b = Bench::new(config(true));
    let custom = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED.bits() as f32;
    let (r, rest) = b.command(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [custom, 10., 0., 0., 0., 0., 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
    assert!(
        texts(&rest).contains(&"No Mission. Can't set AUTO.".to_string()),
        "{rest:?}"
    );
    let (r, _) = b.command(MavCmd::MAV_CMD_MISSION_START, [0.; 7]);
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
}

#[test]
fn auto_flies_the_mission_straight_at_wp_speed_in_still_water() {
    let cfg = config(true);
    let (wp_speed, radius) = (0.125, 2.0); // the thrust limit 0.1 L / T_s; WP_RADIUS
    let points = [[0.9, 0.5], [0.9, 0.6], [0.9, 0.5]];
    let items = vec![
        item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, points[0], 0.0, 0.0), // 10 m west
        item(&cfg, MavCmd::MAV_CMD_NAV_LOITER_TIME, points[1], 30.0, 0.0), // 10 m north of it
        item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, points[2], 0.0, 0.0),
    ];
    let mut b = Bench::with_items(cfg.clone(), items);
    b.arm();
    assert_eq!(b.mode(10), MavResult::MAV_RESULT_ACCEPTED);
    let start = b.ned();
    let mut t = 0.0;
    let mut driving_s = 0.0;
    let mut heard = Vec::new();
    for (k, (p, hold)) in points.iter().zip([0.0, 30.0, 0.0]).enumerate() {
        // Straight at the point from where the item began, arriving WP_RADIUS short of it.
        let dest = cfg.frames.model_to_ned(*p);
        let legs_s = (flowguide_vehicle::nav::distance(b.ned(), dest) - radius) / wp_speed;
        let seq = k as u16 + 1;
        let (at, _) = b
            .run_until(300.0, |o| {
                heard.push(o.msg.clone());
                reached(seq)(o)
            })
            .expect("reached");
        assert!(
            (at - (t + legs_s + hold)).abs() < 2.0 * STEP_TOL_S,
            "item {seq} at {at}"
        );
        if k == 0 {
            assert!(
                (b.ned().north - start.north).abs() < E7_TOL_M,
                "a straight line"
            );
        }
        t = at;
        driving_s += legs_s;
    }
    let out = b.run_for(1.0);
    heard.extend(on_link(&out, 0));
    let said = texts(&heard);
    for text in [
        "Mission: 1 WP",
        "Reached waypoint #1",
        "Finished active loiter",
        "Mission Complete",
    ] {
        assert!(said.iter().any(|t| t == text), "{text}: {said:?}");
    }
    // MIS_DONE_BEHAVE 0: hold, no thrust.
    assert_eq!(b.ap.v.thrust(), [0.0, 0.0]);
    let (_, _, state, auto) = b.ap.v.mission_progress();
    assert_eq!((state, auto), (MissionState::MISSION_STATE_COMPLETE, true));
    // The energy: |u|^2 = 0.01 (model) while driving, 0 at station in still water.
    let want = 0.01 * driving_s / 80.0;
    const ENERGY_TOL: f64 = 0.01 * 6.0 * STEP_TOL_S / 80.0;
    assert!(
        (b.ap.v.boat.energy - want).abs() < ENERGY_TOL,
        "{} vs {want}",
        b.ap.v.boat.energy
    );
}

#[test]
fn auto_steers_straight_at_the_point_ignoring_the_current() {
    let cfg = config(false);
    let target = [0.5, 0.5];
    let items = vec![item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, target, 0.0, 0.0)];
    let mut b = Bench::with_items(cfg.clone(), items);
    b.arm();
    b.mode(10);
    b.run_for(0.02);
    let dest = b.ap.v.destination().expect("the waypoint");
    let start = b.ned();
    let mut off_line = 0.0f64;
    for _ in 0..2000 {
        let pos = b.ned();
        b.run_for(0.02);
        let u = cfg.frames.model_velocity_to_ned(b.ap.v.thrust());
        // The thrust is WP_SPEED straight at the point from where the boat was.
        let (dn, de) = (dest.north - pos.north, dest.east - pos.east);
        let cross = (u.north * de - u.east * dn) / dn.hypot(de);
        assert!(cross.abs() < 1e-9, "thrust {u:?} toward {dn}, {de}");
        assert!((u.north.hypot(u.east) - 0.125).abs() < 1e-9);
        let line = flowguide_vehicle::nav::Leg {
            origin: start,
            dest,
        };
        off_line = off_line.max(flowguide_vehicle::nav::crosstrack(b.ned(), line).abs());
    }
    // The current carried it off the line it started on.
    assert!(off_line > 1.0, "{off_line}");
}

#[test]
fn change_speed_and_waypoint_hold() {
    let cfg = config(true);
    let slow = item(&cfg, MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, 0.0], 1.0, 0.05);
    let items = vec![
        slow,
        item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.95, 0.5], 20.0, 0.0), // 5 m, hold 20 s
        item(&cfg, MavCmd::MAV_CMD_NAV_LOITER_UNLIM, [0.9, 0.5], 0.0, 0.0),
    ];
    let mut b = Bench::with_items(cfg, items);
    b.arm();
    b.mode(10);
    let (t1, _) = b
        .run_until(1.0, reached(1))
        .expect("DO_CHANGE_SPEED done at once");
    assert!(t1 < STEP_TOL_S);
    let dest = b.ap.v.destination().expect("item 2's point");
    let legs_s = (flowguide_vehicle::nav::distance(b.ned(), dest) - 2.0) / 0.05;
    b.run_for(1.0);
    assert!((speed(&b) - 0.05).abs() < 1e-9, "{}", speed(&b));
    // About (5 - 2) / 0.05 = 60 s to arrive, then 20 s held.
    let mut said = Vec::new();
    let (t2, _) = b
        .run_until(200.0, |o| {
            said.push(o.msg.clone());
            reached(2)(o)
        })
        .unwrap();
    assert!((t2 - (t1 + legs_s + 20.0)).abs() < 2.0 * STEP_TOL_S, "{t2}");
    assert!(texts(&said)
        .iter()
        .any(|t| t == "Reached waypoint #2. Loiter for 20 seconds"));
    // LOITER_UNLIM never completes.
    assert!(b.run_until(300.0, reached(3)).is_none());
    assert_eq!(b.ap.v.auto.current, 3);
}

#[test]
fn leaving_auto_stops_the_mission_and_coming_back_resumes_it() {
    let cfg = config(true);
    let items = vec![
        item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.9, 0.5], 0.0, 0.0),
        item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.8, 0.5], 0.0, 0.0),
    ];
    let mut b = Bench::with_items(cfg, items);
    b.arm();
    b.mode(10);
    b.run_until(100.0, reached(1)).unwrap();
    b.mode(4);
    let (_, _, state, auto) = b.ap.v.mission_progress();
    assert_eq!(
        (state, auto),
        (MissionState::MISSION_STATE_NOT_STARTED, false)
    );
    b.run_for(5.0);
    assert_eq!(b.ap.v.thrust(), [0.0, 0.0]);
    b.mode(10);
    assert_eq!(b.ap.v.auto.current, 2, "resumed at the current item");
    assert!(b.run_until(100.0, reached(2)).is_some());
}

fn global_target(b: &Bench, p: [f64; 2], mask: u16) -> MavMessage {
    let (lat, lon) = b.cfg.frames.model_to_global(p);
    MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
        target_system: 1,
        target_component: 1,
        coordinate_frame: relative(),
        type_mask: PositionTargetTypemask::from_bits_truncate(mask),
        lat_int: (lat * 1e7).round() as i32,
        lon_int: (lon * 1e7).round() as i32,
        ..Default::default()
    })
}

#[allow(deprecated)]
fn relative() -> MavFrame {
    MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
}

fn near(a: Ned, b: Ned, tol: f64) -> bool {
    (a.north - b.north).abs() < tol && (a.east - b.east).abs() < tol
}

#[test]
fn guided_drives_to_position_targets_in_every_form_and_reports_them() {
    const POSITION_ONLY: u16 = 0x0DF8;
    let mut b = Bench::new(config(true));
    // Outside a guided mode: ignored.
    b.gcs(global_target(&b, [0.9, 0.5], POSITION_ONLY));
    assert_eq!(b.ap.v.destination(), None);
    b.arm();
    b.mode(15);
    b.gcs(global_target(&b, [0.9, 0.5], POSITION_ONLY));
    let dest = b.cfg.frames.model_to_ned([0.9, 0.5]);
    assert!(near(b.ap.v.destination().unwrap(), dest, E7_TOL_M));
    // Reported as ArduPilot does, so a companion sees the goal.
    let (_, m) = b
        .run_until(2.0, |o| {
            matches!(o.msg, MavMessage::POSITION_TARGET_GLOBAL_INT(_))
        })
        .expect("POSITION_TARGET_GLOBAL_INT");
    let MavMessage::POSITION_TARGET_GLOBAL_INT(p) = m else {
        unreachable!()
    };
    let (lat, lon) = b.cfg.frames.ned_to_global(dest);
    assert_eq!(p.type_mask.bits(), 0xFFF8);
    assert!((p.lat_int - (lat * 1e7).round() as i32).abs() <= 1);
    assert!((p.lon_int - (lon * 1e7).round() as i32).abs() <= 1);
    // It drives there by itself and says so: MISSION_ITEM_REACHED 0, then keeps station.
    let (t, _) = b.run_until(100.0, reached(0)).expect("reached");
    assert!((t - 64.0).abs() < 2.0 + STEP_TOL_S, "{t}");
    b.run_for(5.0);
    assert_eq!(b.ap.v.thrust(), [0.0, 0.0], "at station in still water");

    // LOCAL_NED position (from the EKF origin) and LOCAL_OFFSET_NED (from the boat).
    let local = |frame, x: f32, y: f32| {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            target_system: 1,
            target_component: 1,
            coordinate_frame: frame,
            type_mask: PositionTargetTypemask::from_bits_truncate(POSITION_ONLY),
            x,
            y,
            ..Default::default()
        })
    };
    b.gcs(local(MavFrame::MAV_FRAME_LOCAL_NED, 40.0, 60.0));
    assert_eq!(
        b.ap.v.destination(),
        Some(Ned {
            north: 40.0,
            east: 60.0
        })
    );
    let here = b.ned();
    b.gcs(local(MavFrame::MAV_FRAME_LOCAL_OFFSET_NED, 5.0, -5.0));
    let d = b.ap.v.destination().unwrap();
    assert!(near(
        d,
        Ned {
            north: here.north + 5.0,
            east: here.east - 5.0
        },
        1e-6
    ));
}

#[test]
fn do_reposition_as_mavsdk_sends_it() {
    let mut b = Bench::new(config(true));
    let (lat, lon) = b.cfg.frames.model_to_global([0.9, 0.6]);
    let (x, y) = ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32);
    let global = MavFrame::MAV_FRAME_GLOBAL;
    let cmd = MavCmd::MAV_CMD_DO_REPOSITION;
    let nan = f32::NAN;
    // Not in GUIDED and no CHANGE_MODE flag: DENIED; as COMMAND_LONG: COMMAND_INT_ONLY.
    assert_eq!(
        b.command_int(cmd, global, [nan, 0., 0., nan], x, y).0,
        MavResult::MAV_RESULT_DENIED
    );
    let (r, _) = b.command(cmd, [nan, 1., 0., nan, lat as f32, lon as f32, 0.]);
    assert_eq!(r, MavResult::MAV_RESULT_COMMAND_INT_ONLY);
    assert_eq!(
        b.command_int(cmd, global, [nan, 1., 0., nan], 0, 0).0,
        MavResult::MAV_RESULT_DENIED
    );
    // With the flag (MAVSDK's goto_location): GUIDED, and the target; param1 the speed.
    let (r, _) = b.command_int(cmd, global, [0.05, 1., 0., nan], x, y);
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(b.ap.v.mode.number(), 15);
    let dest = b.cfg.frames.model_to_ned([0.9, 0.6]);
    assert!(near(b.ap.v.destination().unwrap(), dest, E7_TOL_M));
    assert!((b.ap.v.speed_ms - 0.05).abs() < 1e-6);
    // DO_CHANGE_SPEED: in GUIDED yes, in HOLD no.
    assert_eq!(
        b.command(
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1., 0.1, -1., 0., 0., 0., 0.]
        )
        .0,
        MavResult::MAV_RESULT_ACCEPTED
    );
    b.mode(4);
    assert_eq!(
        b.command(
            MavCmd::MAV_CMD_DO_CHANGE_SPEED,
            [1., 0.1, -1., 0., 0., 0., 0.]
        )
        .0,
        MavResult::MAV_RESULT_FAILED
    );
}

fn velocity(vn: f32, ve: f32, ms: u32) -> MavMessage {
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: ms,
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        type_mask: PositionTargetTypemask::from_bits_truncate(0x0DC7),
        vx: vn,
        vy: ve,
        ..Default::default()
    })
}

#[test]
fn nav_guided_enable_hands_the_steering_to_the_companion_until_its_point() {
    let cfg = config(true);
    let hand_over = item(
        &cfg,
        MavCmd::MAV_CMD_NAV_GUIDED_ENABLE,
        [0.9, 0.5],
        1.0,
        0.0,
    );
    assert!(hand_over.target.is_some());
    let items = vec![
        hand_over,
        item(&cfg, MavCmd::MAV_CMD_NAV_WAYPOINT, [0.9, 0.6], 0.0, 0.0),
    ];
    let mut b = Bench::with_items(cfg, items);
    let companion = (1, 191);
    b.send_from(
        1,
        companion,
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..Default::default()
        }),
    );
    b.arm();
    b.mode(10);
    // Velocity setpoints from the companion count now; the vehicle tells it the item's point.
    let (_, m) = b
        .run_until(2.0, |o| {
            o.dest.includes(1) && matches!(o.msg, MavMessage::SET_POSITION_TARGET_GLOBAL_INT(_))
        })
        .expect("the hand-over point to the companion");
    let MavMessage::SET_POSITION_TARGET_GLOBAL_INT(t) = m else {
        unreachable!()
    };
    assert_eq!((t.target_system, t.target_component), companion);
    assert!(b.ap.v.in_guided_mode());
    let ms = (b.tau_s() * 1e3) as u32;
    b.send_from(1, companion, velocity(0.0, -0.1, ms));
    b.run_for(1.0);
    assert_eq!(b.ap.v.setpoints.applied, 1);
    // 10 m west at 0.1 m/s, reached within 2 m: 80 s; the GUID_TIMEOUT needs renewals.
    let mut t_reached = None;
    for k in 0..100 {
        b.send_from(1, companion, velocity(0.0, -0.1, ms + 1000 * k));
        if b.run_for(1.0).iter().any(reached(1)) {
            t_reached = Some(b.tau_s());
            break;
        }
    }
    // Reached within the second ending at `t`.
    let t = t_reached.expect("the hand-over ended at its point");
    assert!(t > 80.0 && t < 81.0 + 2.0 * STEP_TOL_S, "{t}");
    // AUTO steers by itself again: setpoints are ignored, item 2 flown.
    b.send_from(1, companion, velocity(0.0, -0.1, ms + 200_000));
    assert!(!b.ap.v.in_guided_mode());
    assert!(b.run_until(200.0, reached(2)).is_some());
}

#[test]
fn rtl_goes_home_and_keeps_station_there() {
    let mut b = Bench::new(config(true));
    // Home 10 m south of the boot point.
    let home = Ned {
        north: 40.0,
        east: 100.0,
    };
    let (lat, lon) = b.cfg.frames.ned_to_global(home);
    let (r, rest) = b.command(
        MavCmd::MAV_CMD_DO_SET_HOME,
        [0., 0., 0., 0., lat as f32, lon as f32, 0.],
    );
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert!(
        rest.iter()
            .any(|m| matches!(m, MavMessage::HOME_POSITION(_))),
        "{rest:?}"
    );
    b.arm();
    let (r, _) = b.command(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.; 7]);
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(b.ap.v.mode.number(), 11);
    let (t, _) = b.run_until(100.0, reached(0)).expect("home");
    // f32 degrees put home within a metre.
    assert!((t - 64.0).abs() < 8.0, "{t}");
    assert!(near(b.ned(), home, 3.0));
}
