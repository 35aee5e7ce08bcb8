//! # flowguide-plot
//!
//! flowguide's figures as PNG bytes (plotters' bitmap backend, encoded by `image`): the
//! closed-loop track over the current, coloured by thrust; FTLE fields with their ridges; and
//! the drawing pieces the seed's figures are made of (colour maps and bars, quivers, energy
//! paths). Nothing here writes a file: callers write the bytes where they like.
//!
//! | module | what it does |
//! |---|---|
//! | [`draw`] | colour maps, colour bars, quivers, energy paths, FTLE backgrounds; the track figure, several tracks side by side, the FTLE figures |

pub mod draw;

/// A figure could not be drawn or encoded.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the figure: {0}")]
pub struct PlotError(pub String);
