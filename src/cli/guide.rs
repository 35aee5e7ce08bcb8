//! `flowguide guide`: the guidance process (companion computer, component 191) against a
//! vehicle over MAVLink. Runs until Ctrl-C.

use std::path::PathBuf;

use clap::Args;

use super::{load_config, CliError};
use crate::link::signing::Key;
use crate::link::tlog::TlogWriter;
use crate::link::udp::{Endpoint, UdpLink};
use crate::node::store::Store;
use crate::node::{Guidance, Signing};

/// Flags of `flowguide guide`.
#[derive(Debug, Args)]
pub struct GuideArgs {
    /// TOML configuration (flow, mpc, frames, guidance); defaults are the paper's.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// The vehicle's companion link.
    #[arg(long, default_value = "udpout:127.0.0.1:14551")]
    pub vehicle: String,
    /// Write every frame in and out to this pymavlink `.tlog`.
    #[arg(long)]
    pub tlog: Option<PathBuf>,
    /// Where the mission and parameters persist (overrides `guidance.state_dir`).
    #[arg(long)]
    pub state_dir: Option<PathBuf>,
}

/// Runs `flowguide guide`.
pub fn run(args: &GuideArgs) -> Result<(), CliError> {
    let cfg = load_config(args.config.as_deref())?;
    cfg.validate()?;
    let endpoint: Endpoint = args
        .vehicle
        .parse()
        .map_err(|e| CliError::Input(format!("--vehicle: {e}")))?;
    let dir = args
        .state_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from(&cfg.guidance.state_dir));
    let store = Store::open(&dir).map_err(|e| CliError::Other(e.to_string()))?;
    let signing = match &cfg.guidance.signing {
        None => None,
        Some(sg) => {
            // The error names the file, never its contents.
            let key = Key::load(std::path::Path::new(&sg.key_file)).map_err(|e| {
                CliError::Input(format!("invalid `guidance.signing.key_file`: {e}"))
            })?;
            let state = store
                .load_signing()
                .map_err(|e| CliError::Other(e.to_string()))?;
            tracing::info!(link_id = sg.link_id, "signing on");
            Some(Signing {
                key,
                link_id: sg.link_id,
                state,
                store: Some(store.clone()),
            })
        }
    };
    let g =
        Guidance::new(cfg.flow, &cfg, Some(store)).map_err(|e| CliError::Input(e.to_string()))?;
    let tlog = match &args.tlog {
        Some(p) => Some(TlogWriter::create(p).map_err(|source| CliError::Io {
            context: format!("cannot create {}", p.display()),
            source,
        })?),
        None => None,
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|source| CliError::Io {
            context: "cannot start the async runtime".into(),
            source,
        })?;
    rt.block_on(async {
        let link = UdpLink::bind(endpoint.clone())
            .await
            .map_err(|source| CliError::Io {
                context: format!("cannot open {endpoint}"),
                source,
            })?;
        let shutdown = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        let report = crate::node::run(g, link, tlog, signing, shutdown)
            .await
            .map_err(|e| CliError::Other(e.to_string()))?;
        eprintln!(
            "guidance stopped: {} solves, {} missed deadlines, {} fallbacks, max solve {:.3} ms",
            report.guidance.solves,
            report.guidance.missed_deadlines,
            report.guidance.fallbacks,
            report.guidance.max_solve_ms
        );
        if cfg.guidance.signing.is_some() {
            let s = report.signing;
            eprintln!(
                "signing: {} sent signed, {} accepted, {} unsigned ({} writes refused), {} bad signatures, {} replays",
                s.signed_out,
                s.accepted,
                s.unsigned,
                report.guidance.unsigned_refused,
                s.bad_signature,
                s.replayed
            );
        }
        Ok(())
    })
}
