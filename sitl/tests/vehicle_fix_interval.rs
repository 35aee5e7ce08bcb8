//! Intermittent fixes come at the configured interval of vehicle time: the position messages
//! (LOCAL_POSITION_NED, GLOBAL_POSITION_INT, GPS_RAW_INT with a 3-D fix) go out on every link
//! at the first physics step at or after each multiple of `fix_interval_s`, whatever their
//! stream schedule, and at no other step; GPS_RAW_INT says NO_FIX with no position in between;
//! the vehicle counts the fixes it sent.

mod common;

use std::collections::BTreeSet;

use common::bench::{still_water, Bench};
use flowguide_config::Config;
use flowguide_mavlink::dialect::*;
use flowguide_mavlink::MavMessage;

/// Off the 0.2 s grid of the 5 Hz position stream and of the 0.02 s physics step.
const INTERVAL_S: f64 = 7.31;
/// Vehicle seconds run.
const RUN_S: f64 = 100.0;

#[test]
fn fixes_come_at_their_interval_of_vehicle_time_and_nothing_between() {
    let mut cfg = still_water(Config::default());
    cfg.vehicle.sensing.noise_m = 1.0;
    cfg.vehicle.sensing.fix_interval_s = INTERVAL_S;
    cfg.validate().unwrap();
    let mut b = Bench::new(cfg);
    let step_us = b.ap.step_us();
    // Fix k at the first step at or after k F (fix 0 at the first step).
    let expected: BTreeSet<u64> = (0..)
        .map(|k| (k as f64 * INTERVAL_S * 1e6).round() as u64)
        .map(|t| t.div_ceil(step_us).max(1) * step_us)
        .take_while(|&t| t as f64 <= RUN_S * 1e6)
        .collect();
    // Per link (GCS 0, companion 1), per message (LOCAL_POSITION_NED, GLOBAL_POSITION_INT,
    // GPS_RAW_INT with a fix): the vehicle µs of the steps it went out at.
    let mut seen: [[BTreeSet<u64>; 3]; 2] = Default::default();
    let mut no_fix = 0;
    let end = (RUN_S * 1e6) as u64;
    while b.ap.tau_us() < end {
        let sent = b.run_for(step_us as f64 * 1e-6);
        let tau = b.ap.tau_us();
        for (link, seen) in seen.iter_mut().enumerate() {
            for m in common::bench::on_link(&sent, link) {
                match m {
                    MavMessage::LOCAL_POSITION_NED(_) => {
                        seen[0].insert(tau);
                    }
                    MavMessage::GLOBAL_POSITION_INT(_) => {
                        seen[1].insert(tau);
                    }
                    MavMessage::GPS_RAW_INT(p) if p.fix_type == GpsFixType::GPS_FIX_TYPE_3D_FIX => {
                        seen[2].insert(tau);
                    }
                    MavMessage::GPS_RAW_INT(p) => {
                        assert_eq!(p.fix_type, GpsFixType::GPS_FIX_TYPE_NO_FIX);
                        assert_eq!((p.lat, p.lon, p.satellites_visible), (0, 0, 0));
                        no_fix += 1;
                    }
                    _ => {}
                }
            }
        }
    }
    assert_eq!(expected.len(), 14, "{expected:?}");
    for (link, per_message) in seen.iter().enumerate() {
        for (k, s) in per_message.iter().enumerate() {
            assert_eq!(s, &expected, "link {link}, message {k}");
        }
    }
    assert_eq!(b.ap.v.gps.sent, expected.len() as u64);
    // GPS_RAW_INT keeps its 1 Hz schedule between fixes, on both links.
    assert!(no_fix >= 2 * (RUN_S as usize - expected.len()), "{no_fix}");
}
