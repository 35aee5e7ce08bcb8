//! # flowguide-mission
//!
//! What the vehicle (component 1) and the guidance (component 191) share about missions, so
//! that neither has its own copy: the items (their wire fields, what each command asks for,
//! the point in the model frame, the MAV_MISSION_* code of each bad one), the plan id, and the
//! mission protocol's server side with its resends and timeouts.
//!
//! | module | what it does |
//! |---|---|
//! | [`item`] | one item: wire form (MISSION_ITEM_INT and legacy MISSION_ITEM), checks, model-frame point |
//! | [`plan`] | the plan id (CRC-32 of the items) that MISSION_CURRENT.mission_id carries |
//! | [`server`] | the protocol server: uploads staged and committed whole, downloads, clear, partial writes |
//!
//! Frames: points are converted once, by `flowguide_core::frames::ModelFrame`, into the model
//! frame (x east, y north, model length units). Pure: no I/O, no clock (times are arguments).

pub mod item;
pub mod plan;
pub mod server;

pub use item::{Cmd, Geo, MissionItem, WireItem};
pub use server::{Accept, Change, Ctx, Home, Options, Request, Server};
