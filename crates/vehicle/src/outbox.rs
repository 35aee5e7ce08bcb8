//! Where the autopilot's messages go: the link a request came in on, a set of links (a
//! telemetry message due on several), or every link (events).

use flowguide_mavlink::MavMessage;

/// Link indices as bits (link `i` is bit `i`; at most [`MAX_LINKS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkSet(pub u64);

/// Most links a vehicle has.
pub const MAX_LINKS: usize = 64;

impl LinkSet {
    pub fn insert(&mut self, link: usize) {
        self.0 |= 1 << link;
    }

    pub fn contains(self, link: usize) -> bool {
        self.0 & (1 << link) != 0
    }
}

/// Who gets a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dest {
    Link(usize),
    Links(LinkSet),
    All,
}

impl Dest {
    /// Whether link `link` gets it.
    pub fn includes(self, link: usize) -> bool {
        match self {
            Dest::Link(l) => l == link,
            Dest::Links(s) => s.contains(link),
            Dest::All => true,
        }
    }
}

/// One message to send.
#[derive(Debug, Clone)]
pub struct Out {
    pub dest: Dest,
    pub msg: MavMessage,
}

impl Out {
    pub fn to(link: usize, msg: MavMessage) -> Self {
        Self {
            dest: Dest::Link(link),
            msg,
        }
    }

    pub fn all(msg: MavMessage) -> Self {
        Self {
            dest: Dest::All,
            msg,
        }
    }
}
