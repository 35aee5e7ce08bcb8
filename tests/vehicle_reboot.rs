//! A vehicle that reboots is re-synchronised: the guidance says so, drops every vehicle-time
//! mark of the old boot and plans at once from the first report of the new one, instead of
//! waiting for the old boot's next due time. A reboot shows as the clock going back, as the
//! boot instant of SYSTEM_TIME moving (even when the new boot is heard only after its clock
//! has passed the old one's), or it hides in a heartbeat loss, after which the guidance
//! re-synchronises anyway.

mod common;

use common::{
    from_gcs, from_vehicle, heartbeat_armed_guided, loiter_item, mission_count, mission_start,
};
use flowguide_config::Config;
use flowguide_core::mpc::NoClock;
use flowguide_guidance::{Guidance, Inline};
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

type G = Inline<flowguide_core::flow::Flow>;

/// The vehicle at model (1.0, 0.5): 50 m north, 100 m east of the origin.
fn position(time_boot_ms: u32) -> MavMessage {
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms,
        x: 50.0,
        y: 100.0,
        ..Default::default()
    })
}

fn texts(out: &[MavMessage]) -> Vec<String> {
    out.iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(s) => Some(flowguide_mavlink::out::text_of(&s.text[..])),
            _ => None,
        })
        .collect()
}

fn start_mission(g: &mut G) {
    let send = |g: &mut G, m: MavMessage| g.on_frame(&from_gcs(m), 0.0);
    send(g, mission_count(1));
    send(g, loiter_item(0, 500_000, 500_000));
    let out = send(g, mission_start());
    assert!(
        texts(&out).iter().any(|t| t.contains("mission started")),
        "{out:?}"
    );
}

#[test]
fn a_rebooted_vehicle_is_resynchronised_and_planned_for_at_once() {
    let mut g = guidance_flying_a_station();
    // 100 s of vehicle time at 5 Hz: a plan every dt T_s = 8 s.
    for k in 0..500u32 {
        g.on_frame(&from_vehicle(position(200_000 + 200 * k)), 0.0);
    }
    let before = g.stats();
    assert!(before.solves >= 12, "{before:?}");
    assert_eq!(before.clock_resets, 0);

    // Reboot: the clock starts again near zero.
    let out = g.on_frame(&from_vehicle(position(400)), 0.0);
    let t = texts(&out);
    assert!(t.iter().any(|s| s.contains("clock went back")), "{t:?}");
    let after = g.stats();
    assert_eq!(after.clock_resets, 1);
    assert_eq!(
        after.solves,
        before.solves + 1,
        "plans at the first report of the new boot"
    );
    let sp = out.iter().find_map(|m| match m {
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(s) => Some(s.time_boot_ms),
        _ => None,
    });
    assert_eq!(
        sp,
        Some(400),
        "the setpoint is stamped in the new boot's time"
    );
    // And it keeps planning on the new clock, one solve per 8 s.
    for k in 1..=200u32 {
        g.on_frame(&from_vehicle(position(400 + 200 * k)), 0.0);
    }
    assert_eq!(g.stats().solves, after.solves + 5, "{:?}", g.stats());
    assert_eq!(g.stats().clock_resets, 1);
}

fn system_time(boot_unix_us: u64, time_boot_ms: u32) -> MavMessage {
    MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: boot_unix_us + time_boot_ms as u64 * 1000,
        time_boot_ms,
    })
}

fn guidance_flying_a_station() -> G {
    let cfg = Config::default();
    let mut g = Inline::new(
        Guidance::new(cfg.flow.model().unwrap().clone(), &cfg.guidance_config()),
        None,
        NoClock,
    );
    start_mission(&mut g);
    g.on_frame(&from_vehicle(heartbeat_armed_guided()), 0.0);
    g
}

/// Position reports at 5 Hz from `from_ms` for `n` reports, with SYSTEM_TIME each second of
/// the boot at `boot_unix_us` (if any): the messages the guidance answered with.
fn reports(
    g: &mut G,
    boot_unix_us: Option<u64>,
    from_ms: u32,
    n: u32,
    wall: f64,
) -> Vec<MavMessage> {
    let mut out = Vec::new();
    for k in 0..n {
        let ms = from_ms + 200 * k;
        if let Some(b) = boot_unix_us.filter(|_| k % 5 == 0) {
            out.extend(g.on_frame(&from_vehicle(system_time(b, ms)), wall));
        }
        out.extend(g.on_frame(&from_vehicle(position(ms)), wall));
    }
    out
}

#[test]
fn a_reboot_heard_after_the_new_clock_passed_the_old_one_is_caught_by_the_boot_instant() {
    let mut g = guidance_flying_a_station();
    let boot = 1_700_000_000_000_000u64;
    // 100 s of the first boot.
    reports(&mut g, Some(boot), 0, 500, 0.0);
    let before = g.stats();
    assert_eq!(before.clock_resets, 0);
    // Rebooted 100 s of Unix time after the first boot, and heard first at 150 s of the new
    // boot: its clock is past the old one's, so it never went back.
    let out = reports(&mut g, Some(boot + 100_000_000), 150_000, 1, 0.0);
    let t = texts(&out);
    assert!(t.iter().any(|s| s.contains("boot time moved")), "{t:?}");
    assert_eq!(g.stats().clock_resets, 1);
    assert_eq!(
        g.stats().solves,
        before.solves + 1,
        "plans at the first report of the new boot"
    );
    assert_eq!(
        g.stats().missed_deadlines,
        before.missed_deadlines,
        "no step of the old boot counted as missed"
    );
    // The old boot's schedule is gone: one solve per 8 s of the new clock from there.
    reports(&mut g, Some(boot + 100_000_000), 150_200, 200, 0.0);
    assert_eq!(g.stats().solves, before.solves + 6, "{:?}", g.stats());
    assert_eq!(g.stats().clock_resets, 1);
}

#[test]
fn after_a_heartbeat_loss_the_guidance_re_synchronises_whatever_the_clock_says() {
    let mut g = guidance_flying_a_station();
    // No SYSTEM_TIME (an autopilot without a time source sends Unix time 0, which says nothing).
    reports(&mut g, None, 0, 500, 0.0);
    let before = g.stats();
    // Heartbeats stop for more than 3 s of wall time: the link is lost.
    let lost = g.on_timer(10.0);
    assert!(texts(&lost).iter().any(|s| s.contains("heartbeat lost")));
    // It comes back with a clock past the old one (it rebooted meanwhile, unseen).
    let out = g.on_frame(&from_vehicle(heartbeat_armed_guided()), 11.0);
    assert!(texts(&out).iter().any(|s| s.contains("restored")));
    assert!(
        out.iter()
            .any(|m| matches!(m, MavMessage::MISSION_REQUEST_LIST(_))),
        "the vehicle's mission is read again: {out:?}"
    );
    reports(&mut g, None, 150_000, 1, 11.0);
    assert_eq!(
        g.stats().solves,
        before.solves + 1,
        "plans at once, not at the old schedule's next due time"
    );
    assert_eq!(
        g.stats().missed_deadlines,
        before.missed_deadlines,
        "no step of the old schedule counted as missed"
    );
    assert_eq!(g.stats().link_losses, 1);
}
