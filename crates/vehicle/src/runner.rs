//! The vehicle on its links: sockets, routing, the clock, faults, the tlog and the stored
//! mission around the sans-I/O [`Autopilot`].
//!
//! Vehicle time advances in fixed physics steps, `speedup` times faster than the wall clock; if
//! the host falls behind, vehicle time slows down (at most [`MAX_CATCH_UP_STEPS`] steps per 1 ms
//! tick) rather than race ahead of the companion, and the slip is reported. Frames that have
//! arrived are handled before time moves on. Protocol timeouts (mission resends) run on the
//! wall clock, as the clients' do.
//!
//! Links: `gcs` links (several) and one `companion` link, numbered in that order (link n is
//! SRn_). Frames are routed between them by [`flowguide_mavlink::route`] on their header and
//! target fields alone, so a frame this dialect cannot decode (a message id it does not define,
//! an enum value it does not list) is forwarded byte for byte like any other. Frames addressed
//! to the vehicle (or broadcast) are decoded and go to the autopilot; one that does not decode
//! is counted (`frames_undecodable`) and, if it is a command, answered COMMAND_ACK UNSUPPORTED
//! from its bytes ([`flowguide_mavlink::command`]). Each link has its own sequence numbers; a
//! message sent on several links is logged once. Faults ([`crate::faults`]) act on the
//! companion link only.
//!
//! Signing ([`crate::signing`]): with a key, each frame received meets the signing check
//! before anything else; a refused one is counted on its link and goes no further (not
//! logged, routed or handled), and an `udpin` link takes a datagram's sender as its peer only
//! when a frame in it passed (without a key, every datagram's sender, as before). Every frame
//! the vehicle sends is signed; SETUP_SIGNING is handled here, not by the autopilot.

use std::collections::BTreeMap;
use std::future::Future;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use flowguide_core::flow::FlowField;
use flowguide_io::clock::unix_us;
use flowguide_mavlink::codec::{decode_raw, parse, DecodeStats, RawFrame};
use flowguide_mavlink::command;
use flowguide_mavlink::dialect::{MavMessage, MavResult, MavSeverity};
use flowguide_mavlink::out::{statustext, Identity};
use flowguide_mavlink::route::Routes;
use flowguide_mavlink::signing::timestamp_from_unix_us;
use flowguide_mavlink::tlog::TlogWriter;
use flowguide_mavlink::udp::UdpLink;
use flowguide_mission::Geo;
use tokio::sync::mpsc;

use crate::autopilot::{Autopilot, COMP, SYS};
use crate::config::VehicleConfig as Config;
use crate::faults::{Direction, FaultCounts, FaultSettings, Faults};
use crate::outbox::{Out, MAX_LINKS};
use crate::signing::{
    LinkSigningReport, Setup, SigningOptions, SigningStore, SigningStoreError, VehicleSigning,
};
use crate::state::SetpointCounts;
use crate::store::{MissionStore, StoreError};

/// Physics steps one clock tick may run; beyond that vehicle time slips.
pub const MAX_CATCH_UP_STEPS: u64 = 10;

/// Counters of one run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct VehicleReport {
    /// Vehicle time at the end (s).
    pub tau_s: f64,
    pub energy: f64,
    pub frames_in: u64,
    /// Corrupt frames dropped (noise, truncated, bad CRC).
    pub frames_dropped: u64,
    /// Frames of a message id this dialect does not define (routed as broadcasts).
    pub frames_unknown: u64,
    /// Frames addressed to the vehicle whose payload did not decode (an enum value the
    /// dialect does not list); a command among them is answered UNSUPPORTED.
    pub frames_undecodable: u64,
    pub forwarded: u64,
    pub setpoints_applied: u64,
    pub setpoints_not_finite: u64,
    pub setpoints_ignored: u64,
    pub setpoint_timeouts: u64,
    /// Largest vehicle-time delay from the report a setpoint was planned from to its arrival (s).
    pub max_setpoint_lag_s: f64,
    /// Setpoints whose lag exceeded `late_after_s`.
    pub late_setpoints: u64,
    /// Vehicle time given up because the host could not keep up with the speedup (s).
    pub slipped_s: f64,
    /// What the injected faults did.
    pub faults: FaultCounts,
    /// Position fixes sent (each in the position messages of its step, [`crate::sensing`]).
    pub fixes_sent: u64,
    /// What signing saw, per link (gcs links in order, then the companion).
    pub signing: Vec<LinkSigningReport>,
}

/// The links a vehicle talks on.
pub struct Links {
    pub gcs: Vec<UdpLink>,
    pub companion: Option<UdpLink>,
}

/// Options beyond the config.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// A setpoint arriving later than this after the report it was planned from counts as
    /// late (vehicle s). Default: one MPC step, `mpc.dt * T_s`.
    pub late_after_s: f64,
    /// Faults on the companion link (default none).
    pub faults: FaultSettings,
    /// This vehicle's system id (default [`SYS`]).
    pub sys: u8,
    /// Where the mission persists ([`crate::store`]); `None`: in memory only.
    pub state_dir: Option<PathBuf>,
    /// MAVLink 2 signing (default off).
    pub signing: SigningOptions,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            late_after_s: f64::INFINITY,
            faults: FaultSettings::default(),
            sys: SYS,
            state_dir: None,
            signing: SigningOptions::default(),
        }
    }
}

/// Why a vehicle could not run.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    #[error("the stored mission: {0}")]
    Store(#[from] StoreError),
    #[error("the stored signing state: {0}")]
    Signing(#[from] SigningStoreError),
    #[error("{0} links: a vehicle has at most {MAX_LINKS}")]
    TooManyLinks(usize),
}

/// A datagram held back by the link's latency.
enum Held {
    /// To be received from link `.0`.
    In(usize, Vec<u8>, SocketAddr),
    /// To be sent on link `.0`.
    Out(usize, Vec<u8>),
}

struct Node<F: FlowField> {
    ap: Autopilot<F>,
    sys: u8,
    /// One identity (sequence numbers) per link.
    ids: Vec<Identity>,
    routes: Routes,
    links: Vec<Arc<UdpLink>>,
    tlog: Option<TlogWriter>,
    start_unix_us: u64,
    wall0: Instant,
    stats: DecodeStats,
    report: VehicleReport,
    /// Index of the companion link in `links`, if there is one.
    companion: Option<usize>,
    faults: Option<Faults>,
    /// Held datagrams by (release vehicle time in µs, sequence).
    held: BTreeMap<(u64, u64), Held>,
    held_seq: u64,
    store: Option<MissionStore>,
    signing: VehicleSigning,
}

/// The signing timestamp now (wall clock).
fn sign_now() -> u64 {
    timestamp_from_unix_us(unix_us())
}

impl<F: FlowField> Node<F> {
    fn wall_s(&self) -> f64 {
        self.wall0.elapsed().as_secs_f64()
    }

    /// Sends each message to its links, logged once.
    async fn send(&mut self, outs: Vec<Out>) {
        for o in outs {
            let mut logged = false;
            for link in 0..self.links.len() {
                if !o.dest.includes(link) {
                    continue;
                }
                let mut bytes = self.ids[link].frame(&o.msg);
                self.signing.sign(link, &mut bytes, sign_now());
                if !logged {
                    self.log(&bytes);
                    logged = true;
                }
                self.send_raw(link, &bytes).await;
            }
        }
    }

    /// The fate of a datagram crossing `link` now: `None` dropped, `Some(0)` at once, else its
    /// release time (vehicle µs).
    fn fate(&mut self, link: usize, dir: Direction) -> Option<u64> {
        let tau_us = self.ap.tau_us();
        match self.faults.as_mut() {
            Some(f) if Some(link) == self.companion => f.fate(dir, tau_us as f64 * 1e-6).map(|d| {
                if d > 0.0 {
                    tau_us + (d * 1e6).round() as u64
                } else {
                    0
                }
            }),
            _ => Some(0),
        }
    }

    fn hold(&mut self, release_us: u64, h: Held) {
        self.held_seq += 1;
        self.held.insert((release_us, self.held_seq), h);
    }

    /// Sends `bytes` on `link` through its faults.
    async fn send_raw(&mut self, link: usize, bytes: &[u8]) {
        match self.fate(link, Direction::Out) {
            None => {}
            Some(0) => self.send_now(link, bytes).await,
            Some(t) => self.hold(t, Held::Out(link, bytes.to_vec())),
        }
    }

    async fn send_now(&self, link: usize, bytes: &[u8]) {
        if let Err(e) = self.links[link].send(bytes).await {
            tracing::warn!(link = %self.links[link].endpoint, error = %e, "send failed");
        }
    }

    /// A datagram received on `link`, through its faults.
    async fn receive(&mut self, link: usize, bytes: Vec<u8>, from: SocketAddr) {
        match self.fate(link, Direction::In) {
            None => {}
            Some(0) => self.on_datagram(link, &bytes, from).await,
            Some(t) => self.hold(t, Held::In(link, bytes, from)),
        }
    }

    /// Delivers the held datagrams whose time has come.
    async fn release_held(&mut self) {
        while let Some(entry) = self.held.first_entry() {
            if entry.key().0 > self.ap.tau_us() {
                break;
            }
            match entry.remove() {
                Held::In(link, bytes, from) => self.on_datagram(link, &bytes, from).await,
                Held::Out(link, bytes) => self.send_now(link, &bytes).await,
            }
        }
    }

    fn log(&mut self, bytes: &[u8]) {
        if let Some(t) = self.tlog.as_mut() {
            let ts = self.start_unix_us + self.ap.tau_us();
            if let Err(e) = t.write(ts, bytes) {
                tracing::error!(error = %e, "tlog write failed; logging stops");
                self.tlog = None;
            }
        }
    }

    /// Advances vehicle time to `target_us` in physics steps, sending what falls due.
    async fn advance(&mut self, target_us: u64) {
        let h = self.ap.step_us();
        while self.ap.tau_us() + h <= target_us {
            self.release_held().await;
            self.ap.errors_comm = self.stats.corrupt();
            let outs = self.ap.step();
            self.send(outs).await;
        }
    }

    async fn on_datagram(&mut self, link: usize, bytes: &[u8], from: SocketAddr) {
        let frames = decode_raw(bytes, &mut self.stats);
        if !self.signing.on() {
            self.links[link].learn_peer(from);
        }
        let now = sign_now();
        for mut f in frames {
            self.report.frames_in += 1;
            if !self.signing.admit(link, &mut f, now) {
                continue;
            }
            // Replies go to whoever got a frame through (before it is handled).
            self.links[link].learn_peer(from);
            self.log(&f.raw);
            if !(f.sys() == self.sys && f.comp() == COMP) {
                self.routes.learn(link, f.sys(), f.comp());
            }
            let target = f.target();
            for to in self.routes.forward_to(link, target, self.links.len()) {
                self.report.forwarded += 1;
                self.send_raw(to, &f.raw).await;
            }
            if target.includes(self.sys, COMP) {
                match parse(f, &mut self.stats) {
                    Ok(f) => {
                        if let MavMessage::SETUP_SIGNING(s) = &f.msg {
                            self.setup_signing(link, s).await;
                            continue;
                        }
                        let outs = self.ap.on_frame(link, &f, self.wall_s());
                        self.send(outs).await;
                    }
                    Err(raw) => self.answer_undecodable(link, &raw).await,
                }
            }
        }
        self.persist().await;
    }

    /// SETUP_SIGNING received on `link` (it passed the signing check): said on that link.
    async fn setup_signing(
        &mut self,
        link: usize,
        s: &flowguide_mavlink::dialect::SETUP_SIGNING_DATA,
    ) {
        let (severity, text) = match self.signing.setup(link, s) {
            Setup::Accepted { on: true } => (MavSeverity::MAV_SEVERITY_INFO, "Signing key set"),
            Setup::Accepted { on: false } => (MavSeverity::MAV_SEVERITY_INFO, "Signing off"),
            Setup::Refused => (
                MavSeverity::MAV_SEVERITY_WARNING,
                "SETUP_SIGNING refused: vehicle.signing.allow_setup is off",
            ),
        };
        tracing::info!(link = %self.links[link].endpoint, text, "SETUP_SIGNING");
        self.send(vec![Out::to(link, statustext(severity, text))])
            .await;
    }

    /// A command addressed to the vehicle that does not decode (a command id, or a COMMAND_INT
    /// frame, outside the dialect's enums): COMMAND_ACK UNSUPPORTED on the link it came from.
    async fn answer_undecodable(&mut self, link: usize, raw: &RawFrame) {
        if let Some(c) = command::read(raw) {
            tracing::debug!(command = c.command, "undecodable command: unsupported");
            let ack = command::ack(c.from, c.command, MavResult::MAV_RESULT_UNSUPPORTED);
            let mut bytes = self.ids[link].frame_raw(&ack);
            self.signing.sign(link, &mut bytes, sign_now());
            self.log(&bytes);
            self.send_raw(link, &bytes).await;
        }
    }

    /// Writes the stored plan after a change.
    async fn persist(&mut self) {
        let Some(items) = self.ap.take_plan_change() else {
            return;
        };
        let Some(store) = &self.store else {
            return;
        };
        if let Err(e) = store.save(&items) {
            tracing::error!(error = %e, "cannot persist the mission");
            let m = statustext(MavSeverity::MAV_SEVERITY_ERROR, "cannot save the mission");
            self.send(vec![Out::all(m)]).await;
        }
    }
}

/// Runs the vehicle until `shutdown` resolves; returns its counters.
pub async fn run<F: FlowField + Sync + Clone>(
    flow: &F,
    cfg: &Config,
    links: Links,
    tlog: Option<TlogWriter>,
    options: RunOptions,
    shutdown: impl Future<Output = ()>,
) -> Result<VehicleReport, VehicleError> {
    let mut all: Vec<Arc<UdpLink>> = links.gcs.into_iter().map(Arc::new).collect();
    let companion = links.companion.map(|c| {
        all.push(Arc::new(c));
        all.len() - 1
    });
    if all.len() > MAX_LINKS {
        return Err(VehicleError::TooManyLinks(all.len()));
    }
    let store = options.state_dir.as_deref().map(MissionStore::open);
    let geo = Geo {
        frames: &cfg.frames,
        domain: flow.domain(),
    };
    let items = match &store {
        Some(s) => s.load(&geo)?,
        None => Vec::new(),
    };
    if let Some(s) = &store {
        tracing::info!(items = items.len(), file = %s.path().display(), "stored mission");
    }
    let signing = VehicleSigning::new(
        &options.signing,
        options.state_dir.as_deref().map(SigningStore::open),
        all.iter().map(|l| l.endpoint.to_string()).collect(),
        sign_now(),
    )?;
    if signing.on() {
        tracing::info!("MAVLink signing on");
    }
    let (tx, mut rx) = mpsc::channel::<(usize, Vec<u8>, SocketAddr)>(4096);
    let mut readers = Vec::new();
    for (i, l) in all.iter().enumerate() {
        let (l, tx) = (l.clone(), tx.clone());
        readers.push(tokio::spawn(async move {
            let mut buf = vec![0u8; 65_536];
            loop {
                match l.recv_from(&mut buf).await {
                    Ok((n, from)) => {
                        if tx.send((i, buf[..n].to_vec(), from)).await.is_err() {
                            break;
                        }
                    }
                    Err(e) => {
                        tracing::error!(link = %l.endpoint, error = %e, "receive failed");
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                }
            }
        }));
    }
    drop(tx);
    let start_unix_us = unix_us();
    let ap = Autopilot::new(
        flow.clone(),
        cfg,
        all.len(),
        options.sys,
        start_unix_us,
        items,
        options.late_after_s,
    );
    let mut node = Node {
        ap,
        sys: options.sys,
        ids: (0..all.len())
            .map(|_| Identity::new(options.sys, COMP))
            .collect(),
        routes: Routes::default(),
        links: all,
        tlog,
        start_unix_us,
        wall0: Instant::now(),
        stats: DecodeStats::default(),
        report: VehicleReport::default(),
        companion,
        faults: options
            .faults
            .any()
            .then(|| Faults::new(options.faults.clone())),
        held: BTreeMap::new(),
        held_seq: 0,
        store,
        signing,
    };
    let speedup = cfg.vehicle.speedup;
    let max_catch_up_us = MAX_CATCH_UP_STEPS * node.ap.step_us();
    // Vehicle time given up because the host fell behind (µs).
    let mut slipped_us: u64 = 0;
    let mut tick = tokio::time::interval(Duration::from_millis(1));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut last_signing_save = Duration::ZERO;
    tokio::pin!(shutdown);
    tracing::info!(speedup, links = node.links.len(), "vehicle running");
    loop {
        tokio::select! {
            // Frames first: whatever has arrived is applied before vehicle time moves on.
            biased;
            _ = &mut shutdown => break,
            Some((link, bytes, from)) = rx.recv() => node.receive(link, bytes, from).await,
            _ = tick.tick() => {
                while let Ok((link, bytes, from)) = rx.try_recv() {
                    node.receive(link, bytes, from).await;
                }
                if node.wall0.elapsed() >= last_signing_save + Duration::from_secs(1) {
                    node.signing.save();
                    last_signing_save = node.wall0.elapsed();
                }
                let outs = node.ap.on_timer(node.wall_s());
                node.send(outs).await;
                let mut target =
                    (node.wall0.elapsed().as_secs_f64() * speedup * 1e6) as u64 - slipped_us;
                if target > node.ap.tau_us() + max_catch_up_us {
                    // Fell behind (host busy): slow vehicle time down rather than race ahead of
                    // the companion, as a lock-stepped SITL would; the slip is reported.
                    let behind = target - node.ap.tau_us() - max_catch_up_us;
                    slipped_us += behind;
                    target -= behind;
                }
                node.advance(target).await;
            }
        }
    }
    for r in readers {
        r.abort();
    }
    node.signing.save();
    if let Some(t) = node.tlog.as_mut() {
        if let Err(e) = t.flush() {
            tracing::error!(error = %e, "tlog flush failed");
        }
    }
    let SetpointCounts {
        applied,
        not_finite,
        ignored,
        timeouts,
    } = node.ap.v.setpoints;
    let mut report = node.report;
    report.tau_s = node.ap.v.boat.tau_s();
    report.slipped_s = slipped_us as f64 * 1e-6;
    report.energy = node.ap.v.boat.energy;
    report.frames_dropped = node.stats.corrupt();
    report.frames_unknown = node.stats.unknown;
    report.frames_undecodable = node.stats.undecodable;
    report.setpoints_applied = applied;
    report.setpoints_not_finite = not_finite;
    report.setpoints_ignored = ignored;
    report.setpoint_timeouts = timeouts;
    report.max_setpoint_lag_s = node.ap.lag.max_s;
    report.late_setpoints = node.ap.lag.late;
    report.faults = node.faults.as_ref().map(|f| f.counts).unwrap_or_default();
    report.fixes_sent = node.ap.v.gps.sent;
    report.signing = std::mem::take(&mut node.signing.reports);
    tracing::info!(report = ?report, "vehicle stopped");
    Ok(report)
}
