//! The vehicle's `.tlog` holds every frame in and out, with vehicle-time stamps that read back.

mod common;

use common::{config, Client, Vehicle, WAIT};
use flowguide_mavlink::dialect::PARAM_REQUEST_READ_DATA;
use flowguide_mavlink::tlog;
use flowguide_mavlink::MavMessage;

/// Sends of the request from the ground before the test gives up.
const REQUEST_TRIES: usize = 10;

#[test]
fn tlog_frames_and_timestamps() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.tlog");
    let mut gcs = Client::listen(255, 190);
    let v = Vehicle::start(config(50.0), &[gcs.port()], Some(path.clone()));
    // 10 s of vehicle time (0.2 s of wall time at speedup 50).
    let mut last = 0;
    while last < 10_000 {
        let f = gcs
            .wait(WAIT, |f| matches!(f.msg, MavMessage::LOCAL_POSITION_NED(_)))
            .unwrap();
        if let MavMessage::LOCAL_POSITION_NED(p) = f.msg {
            last = p.time_boot_ms;
        }
    }
    // A request from the ground, re-sent until answered: once the answer is back the vehicle
    // has read (and logged) a frame from the ground.
    let request = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: "WP_RADIUS".into(),
    });
    let answered = (0..REQUEST_TRIES).find_map(|_| {
        gcs.reply(&request);
        gcs.wait(WAIT, |f| {
            f.comp() == 1 && matches!(f.msg, MavMessage::PARAM_VALUE(_))
        })
    });
    assert!(answered.is_some(), "WP_RADIUS answered");
    let r = v.stop();
    let (frames, stats) = tlog::read(&path).unwrap();
    assert_eq!(stats.corrupt(), 0);
    assert!(
        frames.windows(2).all(|w| w[0].0 <= w[1].0),
        "timestamps go forward"
    );
    let beats = frames
        .iter()
        .filter(|(_, f)| f.comp() == 1 && matches!(f.msg, MavMessage::HEARTBEAT(_)))
        .count();
    // 1 Hz in vehicle time from boot, over at least 10 s.
    assert!(
        beats >= 10 && (beats as f64) <= r.tau_s + 2.0,
        "{beats} heartbeats in {} s",
        r.tau_s
    );
    // The stamp span is the vehicle time span (both in µs), not the wall time.
    let span_s = (frames.last().unwrap().0 - frames[0].0) as f64 * 1e-6;
    assert!(
        (span_s - r.tau_s).abs() < 0.5,
        "span {span_s} vs vehicle {}",
        r.tau_s
    );
    // The frame received from the ground is logged too.
    assert!(frames.iter().any(|(_, f)| f.sys() == 255));
}
