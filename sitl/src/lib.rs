//! # flowguide-sitl
//!
//! The bundled software-in-the-loop setup: the `flowguide-sitl` binary (the simulated vehicle
//! of `flowguide-vehicle` on UDP links) and `flowguide-mission`, which flies a whole mission in
//! one command (vehicle, guidance and a ground-station role) and scores it.
//!
//! | module | what it does |
//! |---|---|
//! | [`args`] | what the binaries parse alike (config with speedup, GCS links, faults) |
//! | [`mission_run`] | vehicle + guidance + a ground-station role in one process: a whole mission, flown by the guidance or in AUTO (the mission file, the ground-station role, scoring and the run, a module each) |
//! | [`compare`] | one mission flown in AUTO and by the guidance, side by side (`flowguide-mission --compare`) |

pub mod args;
pub mod compare;
pub mod mission_run;
