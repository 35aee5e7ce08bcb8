//! `flowguide guide`: the guidance process (companion computer, component 191) against one
//! vehicle or several over MAVLink. Runs until Ctrl-C.
//!
//! Each `--vehicle [SYSID@]ENDPOINT` is one vehicle with its own guidance task: its own link,
//! state directory (`STATE_DIR/sysN` when there are several), `.tlog` (`NAME.sysN.tlog`) and
//! signing timestamps. Without `SYSID@` the k-th vehicle (from 1) has system id k. The tasks
//! share one thread; MPC solves run on the blocking pool.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{load_config, CliError};
use flowguide_config::Config;
use flowguide_core::mpc::terminal::{TerminalError, ValueGrid};
use flowguide_core::mpc::{TerminalKind, ValueKey};
use flowguide_guidance::store::Store;
use flowguide_guidance::{Guidance, RunReport, Signing};
use flowguide_mavlink::signing::Key;
use flowguide_mavlink::tlog::TlogWriter;
use flowguide_mavlink::udp::{Endpoint, UdpLink};

/// Flags of `flowguide guide`.
#[derive(Debug, Args)]
pub struct GuideArgs {
    /// TOML configuration (flow, mpc, frames, guidance); defaults are the paper's.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A vehicle's companion link, `[SYSID@]ENDPOINT` (repeat for several vehicles).
    #[arg(long, default_value = "udpout:127.0.0.1:14551")]
    pub vehicle: Vec<String>,
    /// Write every frame in and out to this pymavlink `.tlog` (one per vehicle:
    /// `NAME.sysN.tlog` when there are several).
    #[arg(long)]
    pub tlog: Option<PathBuf>,
    /// Where the mission and parameters persist (overrides `guidance.state_dir`).
    #[arg(long)]
    pub state_dir: Option<PathBuf>,
}

/// Parses the `--vehicle` values: (system id, endpoint), ids distinct and in 1..=254.
pub fn parse_vehicles(values: &[String]) -> Result<Vec<(u8, Endpoint)>, CliError> {
    let mut out: Vec<(u8, Endpoint)> = Vec::new();
    for (k, v) in values.iter().enumerate() {
        let (sys, ep) = match v.split_once('@') {
            Some((s, ep)) => {
                let sys: u8 = s
                    .parse()
                    .ok()
                    .filter(|s| (1..=254).contains(s))
                    .ok_or_else(|| {
                        CliError::Input(format!("--vehicle {v}: the system id must be 1-254"))
                    })?;
                (sys, ep)
            }
            None => {
                let sys = u8::try_from(k + 1)
                    .ok()
                    .filter(|s| *s <= 254)
                    .ok_or_else(|| CliError::Input("--vehicle: at most 254 vehicles".into()))?;
                (sys, v.as_str())
            }
        };
        let ep: Endpoint = ep
            .parse()
            .map_err(|e| CliError::Input(format!("--vehicle {v}: {e}")))?;
        if out.iter().any(|(s, _)| *s == sys) {
            return Err(CliError::Input(format!(
                "--vehicle {v}: system id {sys} given twice"
            )));
        }
        out.push((sys, ep));
    }
    Ok(out)
}

/// One vehicle's guidance, ready to run.
struct Task {
    sys: u8,
    endpoint: Endpoint,
    guidance: Guidance<flowguide_core::flow::Flow>,
    store: Store,
    tlog: Option<TlogWriter>,
    signing: Option<Signing>,
}

fn task(
    cfg: &Config,
    sys: u8,
    endpoint: Endpoint,
    dir: &Path,
    tlog: Option<PathBuf>,
    key: Option<&Key>,
) -> Result<Task, CliError> {
    let store = Store::open(dir).map_err(|e| CliError::Other(e.to_string()))?;
    let signing = match (&cfg.guidance.signing, key) {
        (Some(sg), Some(key)) => Some(Signing {
            key: key.clone(),
            link_id: sg.link_id,
            state: store
                .load_signing()
                .map_err(|e| CliError::Other(e.to_string()))?,
        }),
        _ => None,
    };
    cfg.guidance_config().validate()?;
    let flow = super::load_flow(&mut cfg.clone())?.flow;
    let guidance = store
        .restore(flow.clone(), &cfg.guidance_config())
        .map_err(|e| CliError::Input(e.to_string()))?
        .for_vehicle(sys)
        .with_value_tables(flow);
    let tlog = match tlog {
        Some(p) => Some(TlogWriter::create(&p).map_err(|source| CliError::Io {
            context: format!("cannot create {}", p.display()),
            source,
        })?),
        None => None,
    };
    Ok(Task {
        sys,
        endpoint,
        guidance,
        store,
        tlog,
        signing,
    })
}

/// Runs `flowguide guide`.
pub fn run(args: &GuideArgs) -> Result<(), CliError> {
    let cfg = load_config(args.config.as_deref())?;
    cfg.validate()?;
    if cfg.mpc.terminal.kind == TerminalKind::Value {
        // The tables are built during the run, one per goal: a flow they cannot be built for
        // is refused before it starts.
        let key = match cfg.flow.model() {
            Some(f) => ValueKey::new(f, &cfg.mpc, cfg.scenario.goal),
            None => return Err(TerminalError::NotPeriodic { kind: "gridded" }.into()),
        };
        ValueGrid::of(&key)?;
    }
    let vehicles = parse_vehicles(&args.vehicle)?;
    let dir = args
        .state_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(&cfg.guidance.state_dir));
    // The error names the file, never its contents.
    let key =
        match &cfg.guidance.signing {
            None => None,
            Some(sg) => Some(Key::load(Path::new(&sg.key_file)).map_err(|e| {
                CliError::Input(format!("invalid `guidance.signing.key_file`: {e}"))
            })?),
        };
    let several = vehicles.len() > 1;
    let mut tasks = Vec::new();
    for (sys, ep) in vehicles {
        let (d, t) = if several {
            (
                dir.join(format!("sys{sys}")),
                args.tlog
                    .as_deref()
                    .map(|p| flowguide_io::fsio::tagged(p, &format!("sys{sys}"))),
            )
        } else {
            (dir.clone(), args.tlog.clone())
        };
        tasks.push(task(&cfg, sys, ep, &d, t, key.as_ref())?);
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|source| CliError::Io {
            context: "cannot start the async runtime".into(),
            source,
        })?;
    let signing_on = cfg.guidance.signing.is_some();
    rt.block_on(async {
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let mut running = tokio::task::JoinSet::new();
        for t in tasks {
            let link = UdpLink::bind(t.endpoint.clone())
                .await
                .map_err(|source| CliError::Io {
                    context: format!("cannot open {}", t.endpoint),
                    source,
                })?;
            tracing::info!(sys = t.sys, vehicle = %t.endpoint, signing = t.signing.is_some(), "guiding");
            let mut rx = stop_rx.clone();
            let shutdown = async move {
                let _ = rx.wait_for(|&s| s).await;
            };
            let sys = t.sys;
            running.spawn(async move {
                (sys, flowguide_guidance::run(t.guidance, Some(t.store), link, t.tlog, t.signing, shutdown).await)
            });
        }
        tokio::spawn(async move {
            let _ = tokio::signal::ctrl_c().await;
            let _ = stop_tx.send(true);
        });
        let mut reports: Vec<(u8, RunReport)> = Vec::new();
        let mut failure = None;
        while let Some(done) = running.join_next().await {
            match done {
                Ok((sys, Ok(r))) => reports.push((sys, r)),
                Ok((sys, Err(e))) => {
                    // The other vehicles' guidance carries on.
                    tracing::error!(sys, error = %e, "guidance stopped");
                    failure = Some(CliError::Other(format!("vehicle {sys}: {e}")))
                }
                Err(e) => failure = Some(CliError::Other(format!("a guidance task failed: {e}"))),
            }
        }
        reports.sort_by_key(|(s, _)| *s);
        for (sys, report) in &reports {
            closing_lines(*sys, several, report, signing_on);
        }
        failure.map_or(Ok(()), Err)
    })
}

fn closing_lines(sys: u8, several: bool, report: &RunReport, signing_on: bool) {
    let who = if several {
        format!("guidance {sys} stopped")
    } else {
        "guidance stopped".into()
    };
    eprintln!(
        "{who}: {} solves, {} missed deadlines, {} fallbacks, max solve {:.3} ms",
        report.guidance.solves,
        report.guidance.missed_deadlines,
        report.guidance.fallbacks,
        report.guidance.max_solve_ms
    );
    if signing_on {
        let s = report.signing;
        eprintln!(
            "signing: {} sent signed, {} accepted, {} unsigned ({} writes refused), {} bad signatures, {} replays, {} unsigned vehicle reports refused",
            s.signed_out,
            s.accepted,
            s.unsigned,
            report.guidance.unsigned_refused,
            s.bad_signature,
            s.replayed,
            report.guidance.unsigned_vehicle_refused
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vehicles_take_ids_in_order_or_as_given() {
        let v = |xs: &[&str]| parse_vehicles(&xs.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        let got = v(&["udpout:127.0.0.1:1", "udpout:127.0.0.1:2"]).unwrap();
        assert_eq!(got.iter().map(|(s, _)| *s).collect::<Vec<_>>(), vec![1, 2]);
        let got = v(&["7@udpout:127.0.0.1:1"]).unwrap();
        assert_eq!(got[0].0, 7);
        assert!(v(&["1@udpout:127.0.0.1:1", "1@udpout:127.0.0.1:2"]).is_err());
        assert!(v(&["0@udpout:127.0.0.1:1"]).is_err());
        assert!(v(&["x@udpout:127.0.0.1:1"]).is_err());
        assert!(v(&["7@serial:/dev/tty"]).is_err());
        assert_eq!(
            flowguide_io::fsio::tagged(Path::new("/a/g.tlog"), "sys3"),
            PathBuf::from("/a/g.sys3.tlog")
        );
    }
}
