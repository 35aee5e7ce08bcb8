//! The guidance's settings (`[guidance]`, `[guidance.signing]`), and everything it runs on
//! ([`GuidanceConfig`]: the MPC settings, the frames, its own settings, the first goal). They
//! are defined in `flowguide-guidance-settings`, which has no I/O, so that the config file's
//! crate composes them without compiling the guidance; this module re-exports them.

pub use flowguide_guidance_settings::{
    GuidanceConfig, GuidanceSettings, SigningSettings, DEFAULT_TRUSTED_GCS,
};
