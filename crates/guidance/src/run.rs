//! The guidance's async loop: one UDP link to the vehicle, a 1 Hz heartbeat, protocol timers,
//! an optional `.tlog` of every frame in and out, optional MAVLink 2 signing, and a shutdown
//! signal.
//!
//! It performs the machine's effects ([`crate::effect`]) in order: messages are sent on the
//! link, state is persisted through the store (a failed save is handed back to the machine,
//! whose STATUSTEXT goes out in its place), and solves and value tables (read from the store's
//! `terminal/` directory or built there) run on blocking threads, their answers handed back to
//! the machine as they come.
//!
//! With signing ([`Signing`]) every received frame is checked ([`SigningState::check`]):
//! a wrong signature or a replayed timestamp drops it (counted), an unsigned frame goes on
//! marked [`Auth::Unsigned`] (the guidance answers reads, refuses writes), a good one marked
//! [`Auth::Signed`]. Every frame sent is signed. The signing state is saved to the store once a
//! second when it changed, and when the loop ends.
//!
//! A frame that does not decode (a command id or an enum value the dialect does not list) is
//! counted (`undecodable`); if it is a command addressed to the guidance it is answered
//! COMMAND_ACK UNSUPPORTED, built from its bytes ([`flowguide_mavlink::command`]).
//!
//! Before acting on a burst of frames the loop takes every datagram already waiting, and of
//! the vehicle's position reports in it keeps only the newest, so a late guidance plans from
//! the freshest state instead of working through a backlog.

use std::future::Future;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use flowguide_core::flow::FlowField;
use flowguide_core::mpc::terminal::build;
use flowguide_core::mpc::{Clock, ValueKey, ValueTable};
use flowguide_io::clock::{unix_us, WallClock};
use flowguide_io::value_table::{load_or_build, ValueFileError};
use flowguide_mavlink::codec::{decode_raw, parse, Auth, DecodeStats, Frame, RawFrame};
use flowguide_mavlink::command;
use flowguide_mavlink::dialect::MavMessage;
use flowguide_mavlink::dialect::MavResult;
use flowguide_mavlink::out::Identity;
use flowguide_mavlink::signing::{sign, timestamp_from_unix_us, Key, SigningState, Verdict};
use flowguide_mavlink::tlog::TlogWriter;
use flowguide_mavlink::udp::UdpLink;

use crate::effect::Effect;
use crate::guidance::Guidance;
use crate::ids::{GUIDANCE_COMP, VEHICLE_COMP};
use crate::stats::GuidanceStats;
use crate::store::Store;

/// Why the guidance loop stopped early.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("link {endpoint}: {source}")]
    Link {
        endpoint: String,
        #[source]
        source: std::io::Error,
    },
    #[error("telemetry log: {0}")]
    Tlog(#[source] std::io::Error),
}

/// MAVLink 2 signing on the guidance's link.
pub struct Signing {
    pub key: Key,
    /// Link id of the signatures sent.
    pub link_id: u8,
    /// Local timestamp and streams (load it from the store to refuse replays across restarts;
    /// the run saves it there).
    pub state: SigningState,
}

impl Signing {
    /// Checks a received frame and marks it; false if it is to be dropped.
    fn admit(&mut self, f: &mut RawFrame, report: &mut SigningReport) -> bool {
        match self.state.check(&f.raw, f.sys(), f.comp(), &self.key) {
            Verdict::Accepted => {
                report.accepted += 1;
                f.auth = Auth::Signed;
                true
            }
            Verdict::Unsigned => {
                report.unsigned += 1;
                f.auth = Auth::Unsigned;
                true
            }
            Verdict::BadSignature => {
                report.bad_signature += 1;
                tracing::debug!(sys = f.sys(), comp = f.comp(), "bad signature, dropped");
                false
            }
            Verdict::Replayed => {
                report.replayed += 1;
                tracing::debug!(sys = f.sys(), comp = f.comp(), "replayed frame, dropped");
                false
            }
        }
    }

    fn save(&self, store: Option<&Store>) {
        if let Some(Err(e)) = store.map(|s| s.save_signing(&self.state)) {
            tracing::warn!(error = %e, "signing state not saved");
        }
    }
}

/// What signing saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SigningReport {
    /// Frames sent signed.
    pub signed_out: u64,
    /// Frames received with a good signature.
    pub accepted: u64,
    /// Frames received unsigned (reads answered, writes refused).
    pub unsigned: u64,
    /// Frames dropped for a wrong signature.
    pub bad_signature: u64,
    /// Frames dropped as replays (or a new stream more than a minute old).
    pub replayed: u64,
}

/// What a finished run reports.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct RunReport {
    pub guidance: GuidanceStats,
    pub decode: DecodeStatsReport,
    pub signing: SigningReport,
}

/// [`DecodeStats`] as a report.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct DecodeStatsReport {
    pub frames: u64,
    /// Corrupt frames (noise, truncated, bad CRC).
    pub dropped: u64,
    /// Frames that did not decode for a reason of meaning (an unknown message id, an enum
    /// value the dialect does not list).
    pub undecodable: u64,
}

/// Runs the guidance over `link` until `shutdown` resolves, persisting its state (and the
/// signing state) in `store`.
pub async fn run<F: FlowField + Clone + Send + 'static>(
    mut g: Guidance<F>,
    store: Option<Store>,
    link: UdpLink,
    mut tlog: Option<TlogWriter>,
    mut signing: Option<Signing>,
    shutdown: impl Future<Output = ()>,
) -> Result<RunReport, NodeError> {
    let mut srep = SigningReport::default();
    let now_ts = || timestamp_from_unix_us(unix_us());
    if let Some(sg) = signing.as_mut() {
        sg.state.advance(now_ts());
    }
    let mut saved = signing.as_ref().map(|sg| sg.state.clone());
    let clock = WallClock::new();
    let sys = g.vehicle_sys();
    let mut id = Identity::new(sys, GUIDANCE_COMP);
    let mut stats = DecodeStats::default();
    let mut buf = vec![0u8; 65_536];
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    // Re-armed after each tick at the pace's period ([`crate::pace`]).
    let timer = tokio::time::sleep(Duration::ZERO);
    tokio::pin!(timer);
    let link_err = |source| NodeError::Link {
        endpoint: link.endpoint.to_string(),
        source,
    };
    // Solves run on a blocking thread; their answers come back here.
    let (solved_tx, mut solved_rx) = tokio::sync::mpsc::unbounded_channel();
    // So do value tables ([`crate::tables`]).
    let (table_tx, mut table_rx) = tokio::sync::mpsc::unbounded_channel();
    let tables_dir = store.as_ref().map(|s| s.value_tables_dir());
    let clock = std::sync::Arc::new(clock);
    tokio::pin!(shutdown);
    tracing::info!(vehicle = %link.endpoint, "guidance running");
    loop {
        let mut effects: Vec<Effect<F>> = Vec::new();
        let mut outs: Vec<MavMessage> = Vec::new();
        // Answers built from bytes (COMMAND_ACKs of commands the dialect cannot hold).
        let mut raw_outs = Vec::new();
        tokio::select! {
            _ = &mut shutdown => break,
            _ = beat.tick() => {
                outs.push(g.heartbeat());
                if let Some(sg) = signing.as_mut() {
                    sg.state.advance(now_ts());
                    if saved.as_ref() != Some(&sg.state) {
                        sg.save(store.as_ref());
                        saved = Some(sg.state.clone());
                    }
                }
            }
            _ = &mut timer => {
                effects = g.on_timer(clock.now_s());
                let period = Duration::from_secs_f64(g.timer_period_s());
                timer.as_mut().reset(tokio::time::Instant::now() + period);
            }
            Some(done) = solved_rx.recv() => effects = g.on_solved(done),
            Some(table) = table_rx.recv() => effects = g.on_table(table),
            r = link.recv(&mut buf) => {
                let n = r.map_err(link_err)?;
                let mut frames = decode_raw(&buf[..n], &mut stats);
                while let Some(n) = link.try_recv(&mut buf).map_err(link_err)? {
                    frames.extend(decode_raw(&buf[..n], &mut stats));
                }
                if let Some(t) = tlog.as_mut() {
                    for f in &frames {
                        t.write(unix_us(), &f.raw).map_err(NodeError::Tlog)?;
                    }
                }
                if let Some(sg) = signing.as_mut() {
                    frames.retain_mut(|f| sg.admit(f, &mut srep));
                }
                let frames: Vec<Frame> = frames
                    .into_iter()
                    .filter_map(|f| match parse(f, &mut stats) {
                        Ok(f) => Some(f),
                        Err(raw) => {
                            raw_outs.extend(unsupported(&raw, sys));
                            None
                        }
                    })
                    .collect();
                let newest = newest_position(&frames, sys);
                for (k, f) in frames.iter().enumerate() {
                    if is_vehicle_position(f, sys) && Some(k) != newest {
                        continue;
                    }
                    effects.extend(g.on_frame(f, clock.now_s()));
                }
            }
        }
        for e in effects {
            match e {
                Effect::Send(m) => outs.push(m),
                Effect::Persist(change) => {
                    if let Some(Err(e)) = store.as_ref().map(|s| s.persist(&change)) {
                        outs.push(g.on_save_failed(&change, &e));
                    }
                }
                Effect::Solve(job) => {
                    let (tx, clock) = (solved_tx.clone(), clock.clone());
                    tokio::task::spawn_blocking(move || {
                        let _ = tx.send(job.run(&*clock));
                    });
                }
                Effect::Table(key) => {
                    let (tx, dir) = (table_tx.clone(), tables_dir.clone());
                    tokio::task::spawn_blocking(move || {
                        let _ = tx.send(value_table_in(*key, dir.as_deref()));
                    });
                }
            }
        }
        let framed = outs.iter().map(|m| id.frame(m)).collect::<Vec<_>>();
        let framed_raw = raw_outs.iter().map(|m| id.frame_raw(m)).collect::<Vec<_>>();
        for mut bytes in framed.into_iter().chain(framed_raw) {
            if let Some(sg) = signing.as_mut() {
                let ts = sg.state.next_outgoing(now_ts());
                if sign(&mut bytes, &sg.key, sg.link_id, ts) {
                    srep.signed_out += 1;
                }
            }
            link.send(&bytes).await.map_err(link_err)?;
            if let Some(t) = tlog.as_mut() {
                t.write(unix_us(), &bytes).map_err(NodeError::Tlog)?;
            }
        }
    }
    if let Some(t) = tlog.as_mut() {
        t.flush().map_err(NodeError::Tlog)?;
    }
    if let Some(sg) = &signing {
        sg.save(store.as_ref());
    }
    let report = RunReport {
        guidance: g.stats(),
        decode: DecodeStatsReport {
            frames: stats.frames,
            dropped: stats.corrupt(),
            undecodable: stats.unknown + stats.undecodable,
        },
        signing: srep,
    };
    tracing::info!(?report, "guidance stopped");
    Ok(report)
}

/// The value table of `key` ([`Effect::Table`]): read from the store's tables directory, or
/// built and written there (without a store: built, not kept).
pub fn value_table(
    key: ValueKey,
    store: Option<&Store>,
) -> Result<Arc<ValueTable>, ValueFileError> {
    value_table_in(key, store.map(|s| s.value_tables_dir()).as_deref())
}

fn value_table_in(key: ValueKey, dir: Option<&Path>) -> Result<Arc<ValueTable>, ValueFileError> {
    let mut quiet = |_: usize, _: usize| {};
    let table = match dir {
        Some(d) => load_or_build(key, d, &mut quiet)?.0,
        None => build(key, &mut quiet)?,
    };
    Ok(Arc::new(table))
}

/// COMMAND_ACK UNSUPPORTED for an undecodable command addressed to this guidance (broadcast
/// ones are the autopilot's to answer).
fn unsupported(raw: &RawFrame, sys: u8) -> Option<flowguide_mavlink::codec::RawMessage> {
    let c = command::read(raw)?;
    (c.target.system == sys && c.target.component == GUIDANCE_COMP)
        .then(|| command::ack(c.from, c.command, MavResult::MAV_RESULT_UNSUPPORTED))
}

fn is_vehicle_position(f: &Frame, sys: u8) -> bool {
    f.sys() == sys && f.comp() == VEHICLE_COMP && matches!(f.msg, MavMessage::LOCAL_POSITION_NED(_))
}

fn newest_position(frames: &[Frame], sys: u8) -> Option<usize> {
    frames.iter().rposition(|f| is_vehicle_position(f, sys))
}
