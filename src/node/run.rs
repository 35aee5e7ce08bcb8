//! The guidance's async loop: one UDP link to the vehicle, a 1 Hz heartbeat, protocol timers,
//! an optional `.tlog` of every frame in and out, and a shutdown signal.
//!
//! Before acting on a burst of frames the loop takes every datagram already waiting, and of
//! the vehicle's position reports in it keeps only the newest, so a late guidance plans from
//! the freshest state instead of working through a backlog.

use std::future::Future;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use mavlink::dialects::common::MavMessage;

use super::guidance::{Guidance, GuidanceStats, GUIDANCE_COMP, VEHICLE_COMP, VEHICLE_SYS};
use crate::flow::FlowField;
use crate::link::codec::{decode, DecodeStats, Frame};
use crate::link::out::Identity;
use crate::link::tlog::TlogWriter;
use crate::link::udp::UdpLink;
use crate::mpc::Clock;
use crate::wallclock::WallClock;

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

/// What a finished run reports.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct RunReport {
    pub guidance: GuidanceStats,
    pub decode: DecodeStatsReport,
}

/// [`DecodeStats`] as a report.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct DecodeStatsReport {
    pub frames: u64,
    pub dropped: u64,
}

fn unix_us() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_micros() as u64)
        .unwrap_or(0)
}

/// Runs the guidance over `link` until `shutdown` resolves.
pub async fn run<F: FlowField + Clone + Send + 'static>(
    mut g: Guidance<F>,
    link: UdpLink,
    mut tlog: Option<TlogWriter>,
    shutdown: impl Future<Output = ()>,
) -> Result<RunReport, NodeError> {
    let clock = WallClock::new();
    let mut id = Identity::new(VEHICLE_SYS, GUIDANCE_COMP);
    let mut stats = DecodeStats::default();
    let mut buf = vec![0u8; 65_536];
    let mut beat = tokio::time::interval(Duration::from_secs(1));
    let mut timer = tokio::time::interval(Duration::from_millis(100));
    let link_err = |source| NodeError::Link {
        endpoint: link.endpoint.to_string(),
        source,
    };
    // Solves run on a blocking thread; their answers come back here.
    let (solved_tx, mut solved_rx) = tokio::sync::mpsc::unbounded_channel();
    let clock = std::sync::Arc::new(clock);
    tokio::pin!(shutdown);
    tracing::info!(vehicle = %link.endpoint, "guidance running");
    loop {
        let mut outs: Vec<MavMessage> = Vec::new();
        tokio::select! {
            _ = &mut shutdown => break,
            _ = beat.tick() => outs.push(g.heartbeat()),
            _ = timer.tick() => outs.extend(g.on_timer(clock.now_s())),
            Some(done) = solved_rx.recv() => outs.extend(g.on_solved(done)),
            r = link.recv(&mut buf) => {
                let n = r.map_err(link_err)?;
                let mut frames = decode(&buf[..n], &mut stats);
                while let Some(n) = link.try_recv(&mut buf).map_err(link_err)? {
                    frames.extend(decode(&buf[..n], &mut stats));
                }
                let newest = newest_position(&frames);
                for (k, f) in frames.iter().enumerate() {
                    if let Some(t) = tlog.as_mut() {
                        t.write(unix_us(), &f.raw).map_err(NodeError::Tlog)?;
                    }
                    if is_vehicle_position(f) && Some(k) != newest {
                        continue;
                    }
                    let (out, job) = g.on_frame(f, clock.now_s());
                    outs.extend(out);
                    if let Some(job) = job {
                        let (tx, clock) = (solved_tx.clone(), clock.clone());
                        tokio::task::spawn_blocking(move || {
                            let _ = tx.send(job.run(&*clock));
                        });
                    }
                }
            }
        }
        for m in &outs {
            let bytes = id.frame(m);
            link.send(&bytes).await.map_err(link_err)?;
            if let Some(t) = tlog.as_mut() {
                t.write(unix_us(), &bytes).map_err(NodeError::Tlog)?;
            }
        }
    }
    if let Some(t) = tlog.as_mut() {
        t.flush().map_err(NodeError::Tlog)?;
    }
    let report = RunReport {
        guidance: g.stats(),
        decode: DecodeStatsReport {
            frames: stats.frames,
            dropped: stats.dropped(),
        },
    };
    tracing::info!(?report, "guidance stopped");
    Ok(report)
}

fn is_vehicle_position(f: &Frame) -> bool {
    f.sys() == VEHICLE_SYS
        && f.comp() == VEHICLE_COMP
        && matches!(f.msg, MavMessage::LOCAL_POSITION_NED(_))
}

fn newest_position(frames: &[Frame]) -> Option<usize> {
    frames.iter().rposition(is_vehicle_position)
}
