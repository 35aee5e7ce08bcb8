//! # flowguide-io
//!
//! The host edge of flowguide: files and clocks. Everything the core must not do (open files,
//! read the time) that more than one binary needs is here, once.
//!
//! | module | what it does |
//! |---|---|
//! | [`fsio`] | atomic writes (a reader sees the old file or the whole new one), per-vehicle file names |
//! | [`npy`] | NumPy `.npy` arrays |
//! | [`clock`] | the wall clock (`WallClock`, a core `Clock`) and Unix microseconds |
//! | [`logging`] | the binaries' log subscriber (`FLOWGUIDE_LOG`) |
//! | [`value_table`] | the MPC's terminal value tables cached in files, keyed by what they depend on |

pub mod clock;
pub mod fsio;
pub mod logging;
pub mod npy;
pub mod value_table;
