//! UDP endpoints as MAVLink tools spell them, and the link that speaks one.
//!
//! * `udpin:HOST:PORT` listens on HOST:PORT and answers the peer it last heard from (nothing
//!   is sent before a peer is heard), as pymavlink and MAVProxy do.
//! * `udpout:HOST:PORT` sends to HOST:PORT from an ephemeral port and takes replies there.
//!
//! One datagram may carry several frames; each send is one frame.

use std::net::SocketAddr;
use std::sync::Mutex;

use tokio::net::UdpSocket;

/// How a link uses its socket.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Listen on the address; reply to the last peer.
    In,
    /// Send to the address.
    Out,
}

/// A parsed `udpin:` / `udpout:` URL.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    pub mode: Mode,
    pub addr: SocketAddr,
}

/// A URL that is not `udpin:HOST:PORT` or `udpout:HOST:PORT`.
#[derive(Debug, thiserror::Error)]
#[error("bad link URL `{url}`: {reason} (expected udpin:HOST:PORT or udpout:HOST:PORT)")]
pub struct BadEndpoint {
    pub url: String,
    pub reason: String,
}

impl std::str::FromStr for Endpoint {
    type Err = BadEndpoint;
    fn from_str(url: &str) -> Result<Self, BadEndpoint> {
        let bad = |reason: &str| BadEndpoint {
            url: url.to_string(),
            reason: reason.to_string(),
        };
        let (mode, rest) = if let Some(r) = url.strip_prefix("udpin:") {
            (Mode::In, r)
        } else if let Some(r) = url.strip_prefix("udpout:") {
            (Mode::Out, r)
        } else if url.starts_with("udp:") {
            return Err(bad("say udpin: or udpout:"));
        } else {
            return Err(bad("unknown scheme"));
        };
        let rest = if let Some(port) = rest.strip_prefix(':') {
            format!("0.0.0.0:{port}")
        } else {
            rest.replace("localhost", "127.0.0.1")
        };
        let addr = rest
            .parse::<SocketAddr>()
            .map_err(|e| bad(&format!("address: {e}")))?;
        Ok(Self { mode, addr })
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self.mode {
            Mode::In => "udpin",
            Mode::Out => "udpout",
        };
        write!(f, "{s}:{}", self.addr)
    }
}

/// A bound UDP link.
pub struct UdpLink {
    pub endpoint: Endpoint,
    sock: UdpSocket,
    peer: Mutex<Option<SocketAddr>>,
}

impl UdpLink {
    /// Binds the endpoint's socket.
    pub async fn bind(endpoint: Endpoint) -> std::io::Result<Self> {
        let (sock, peer) = match endpoint.mode {
            Mode::In => (UdpSocket::bind(endpoint.addr).await?, None),
            Mode::Out => {
                let local: SocketAddr = if endpoint.addr.is_ipv4() {
                    "0.0.0.0:0".parse().expect("literal")
                } else {
                    "[::]:0".parse().expect("literal")
                };
                (UdpSocket::bind(local).await?, Some(endpoint.addr))
            }
        };
        Ok(Self {
            endpoint,
            sock,
            peer: Mutex::new(peer),
        })
    }

    /// The local address (for `udpin:...:0`, the port the system picked).
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.sock.local_addr()
    }

    /// Receives one datagram into `buf`; an `udpin` link remembers the sender as its peer.
    pub async fn recv(&self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            match self.sock.recv_from(buf).await {
                Ok((n, from)) => {
                    if self.endpoint.mode == Mode::In {
                        *self.peer.lock().expect("peer lock") = Some(from);
                    }
                    return Ok(n);
                }
                // An ICMP "port unreachable" from an earlier send: not this datagram's problem.
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// Receives one datagram and its sender without taking the sender as the peer: the caller
    /// decides ([`Self::learn_peer`]), e.g. only once a frame in it is authenticated.
    pub async fn recv_from(&self, buf: &mut [u8]) -> std::io::Result<(usize, SocketAddr)> {
        loop {
            match self.sock.recv_from(buf).await {
                Ok(r) => return Ok(r),
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// An `udpin` link answers `from` from now on (an `udpout` link keeps its target).
    pub fn learn_peer(&self, from: SocketAddr) {
        if self.endpoint.mode == Mode::In {
            *self.peer.lock().expect("peer lock") = Some(from);
        }
    }

    /// A datagram already waiting, if any (never blocks).
    pub fn try_recv(&self, buf: &mut [u8]) -> std::io::Result<Option<usize>> {
        loop {
            match self.sock.try_recv_from(buf) {
                Ok((n, from)) => {
                    if self.endpoint.mode == Mode::In {
                        *self.peer.lock().expect("peer lock") = Some(from);
                    }
                    return Ok(Some(n));
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(None),
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// Sends one frame to the peer; `Ok(false)` if there is no peer yet.
    pub async fn send(&self, bytes: &[u8]) -> std::io::Result<bool> {
        let peer = *self.peer.lock().expect("peer lock");
        let Some(peer) = peer else { return Ok(false) };
        match self.sock.send_to(bytes, peer).await {
            Ok(_) => Ok(true),
            // Nobody listening (yet) on a udpout target is normal for a GCS port.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(false),
            Err(e) => Err(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls() {
        let e: Endpoint = "udpin:127.0.0.1:14551".parse().unwrap();
        assert_eq!(e.mode, Mode::In);
        assert_eq!(e.addr.port(), 14551);
        let e: Endpoint = "udpout:localhost:14550".parse().unwrap();
        assert_eq!(
            (e.mode, e.to_string()),
            (Mode::Out, "udpout:127.0.0.1:14550".into())
        );
        let e: Endpoint = "udpin::5000".parse().unwrap();
        assert_eq!(e.addr.to_string(), "0.0.0.0:5000");
        for bad in [
            "tcp:1.2.3.4:5",
            "udp:1.2.3.4:5",
            "udpin:nowhere",
            "udpout:1.2.3.4:99999",
        ] {
            let err = bad.parse::<Endpoint>().unwrap_err();
            assert!(err.to_string().contains(bad), "{err}");
        }
    }
}
