//! An in-process vehicle on local UDP ports, and blocking MAVLink clients for the tests.

// Each test binary uses a different part of this.
#![allow(dead_code)]

pub mod bench;
pub mod duo;

use std::net::UdpSocket;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use flowguide_config::Config;
use flowguide_mavlink::codec::{decode, DecodeStats, Frame};
use flowguide_mavlink::out::Identity;
use flowguide_mavlink::tlog::TlogWriter;
use flowguide_mavlink::udp::UdpLink;
use flowguide_mavlink::MavMessage;
use flowguide_vehicle::{run, Links, RunOptions, VehicleReport};
use tokio::sync::watch;

/// A blocking MAVLink endpoint with an identity.
pub struct Client {
    pub sock: UdpSocket,
    pub id: Identity,
    stats: DecodeStats,
    pending: Vec<Frame>,
    /// Who sent the last datagram (a `udpin`-style reply address).
    pub peer: Option<std::net::SocketAddr>,
}

impl Client {
    /// Listens on a free port (the vehicle's `udpout` GCS link points here).
    pub fn listen(sys: u8, comp: u8) -> Self {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_millis(50)))
            .unwrap();
        Self {
            sock,
            id: Identity::new(sys, comp),
            stats: DecodeStats::default(),
            pending: Vec::new(),
            peer: None,
        }
    }

    pub fn port(&self) -> u16 {
        self.sock.local_addr().unwrap().port()
    }

    /// Sends to `port` on 127.0.0.1.
    pub fn send_to(&mut self, port: u16, msg: &MavMessage) {
        let b = self.id.frame(msg);
        self.sock.send_to(&b, ("127.0.0.1", port)).unwrap();
    }

    /// Replies to the last peer heard (as pymavlink's `udpin:` does).
    pub fn reply(&mut self, msg: &MavMessage) {
        let b = self.id.frame(msg);
        let peer = self.peer.expect("a peer has been heard");
        self.sock.send_to(&b, peer).unwrap();
    }

    /// The next frame satisfying `want` within `timeout`.
    pub fn wait(
        &mut self,
        timeout: Duration,
        mut want: impl FnMut(&Frame) -> bool,
    ) -> Option<Frame> {
        let end = Instant::now() + timeout;
        let mut buf = [0u8; 2048];
        loop {
            while !self.pending.is_empty() {
                let f = self.pending.remove(0);
                if want(&f) {
                    return Some(f);
                }
            }
            if Instant::now() > end {
                return None;
            }
            if let Ok((n, from)) = self.sock.recv_from(&mut buf) {
                self.peer = Some(from);
                self.pending.extend(decode(&buf[..n], &mut self.stats));
            }
        }
    }

    /// Drops everything received so far (what is queued now; never waits).
    pub fn drain(&mut self) {
        self.pending.clear();
        let mut buf = [0u8; 2048];
        self.sock.set_nonblocking(true).unwrap();
        while self.sock.recv_from(&mut buf).is_ok() {}
        self.sock.set_nonblocking(false).unwrap();
    }
}

/// A vehicle running on its own thread.
pub struct Vehicle {
    pub companion_port: u16,
    stop: watch::Sender<bool>,
    thread: Option<std::thread::JoinHandle<VehicleReport>>,
}

impl Vehicle {
    /// Starts a vehicle with `cfg`, GCS links to `gcs_ports`, and an optional tlog.
    pub fn start(cfg: Config, gcs_ports: &[u16], tlog: Option<PathBuf>) -> Self {
        let options = RunOptions {
            late_after_s: 8.0,
            ..Default::default()
        };
        Self::start_with(cfg, gcs_ports, tlog, options)
    }

    /// [`Vehicle::start`] with `options` (a state directory, faults, ...).
    pub fn start_with(
        cfg: Config,
        gcs_ports: &[u16],
        tlog: Option<PathBuf>,
        options: RunOptions,
    ) -> Self {
        let (stop, rx) = watch::channel(false);
        let (port_tx, port_rx) = std::sync::mpsc::channel();
        let ports = gcs_ports.to_vec();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            rt.block_on(async move {
                let mut gcs = Vec::new();
                for p in ports {
                    gcs.push(
                        UdpLink::bind(format!("udpout:127.0.0.1:{p}").parse().unwrap())
                            .await
                            .unwrap(),
                    );
                }
                let companion = UdpLink::bind("udpin:127.0.0.1:0".parse().unwrap())
                    .await
                    .unwrap();
                port_tx
                    .send(companion.local_addr().unwrap().port())
                    .unwrap();
                let links = Links {
                    gcs,
                    companion: Some(companion),
                };
                let tlog = tlog.map(|p| TlogWriter::create(&p).unwrap());
                let mut rx = rx;
                run(
                    cfg.flow.model().unwrap(),
                    &cfg.vehicle_config(),
                    links,
                    tlog,
                    options,
                    async move {
                        let _ = rx.wait_for(|&s| s).await;
                    },
                )
                .await
                .expect("the vehicle runs")
            })
        });
        let companion_port = port_rx.recv_timeout(Duration::from_secs(10)).unwrap();
        Self {
            companion_port,
            stop,
            thread: Some(thread),
        }
    }

    /// Stops the vehicle and returns its report.
    pub fn stop(mut self) -> VehicleReport {
        let _ = self.stop.send(true);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Vehicle {
    fn drop(&mut self) {
        let _ = self.stop.send(true);
    }
}

/// The default config at a given speedup.
pub fn config(speedup: f64) -> Config {
    let mut c = Config::default();
    c.vehicle.speedup = speedup;
    c.scenario.start = [1.0, 0.5];
    c
}

/// A quiet vehicle (1 Hz position and named values, real time), so that a client socket's
/// receive queue never overflows while the test reads another one.
pub fn quiet_config() -> Config {
    let mut c = config(1.0);
    c.vehicle.position_rate_hz = 1.0;
    c.vehicle.named_value_rate_hz = 1.0;
    c
}

pub const WAIT: Duration = Duration::from_secs(5);

/// The SITL config (`config/sitl.toml`) with `speedup`, and the README's station-keeping
/// mission cut to `duration` model time units, both validated.
pub fn station_keep(
    speedup: f64,
    duration: f64,
) -> (Config, flowguide_sitl::mission_run::MissionFile) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut cfg = Config::from_toml_str(
        &std::fs::read_to_string(root.join("config/sitl.toml")).unwrap(),
        "sitl.toml",
    )
    .unwrap();
    cfg.vehicle.speedup = speedup;
    cfg.validate().unwrap();
    let text = std::fs::read_to_string(root.join("config/missions/station-keep.toml")).unwrap();
    let mut mission = flowguide_sitl::mission_run::MissionFile::from_toml_str(&text).unwrap();
    mission.duration = duration;
    mission.validate(&cfg).unwrap();
    (cfg, mission)
}

/// Flies `mission` with `faults` on the companion link; the outputs go to `out_dir`.
pub fn fly(
    cfg: &Config,
    mission: &flowguide_sitl::mission_run::MissionFile,
    faults: flowguide_vehicle::faults::FaultSettings,
    out_dir: &std::path::Path,
) -> flowguide_sitl::mission_run::MissionSummary {
    let opts = flowguide_sitl::mission_run::RunnerOptions {
        gcs: vec![],
        out_dir: out_dir.to_path_buf(),
        progress: false,
        faults,
        signing: flowguide_sitl::args::vehicle_signing(cfg).unwrap(),
    };
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(flowguide_sitl::mission_run::run(cfg, mission, &opts))
        .unwrap()
}
