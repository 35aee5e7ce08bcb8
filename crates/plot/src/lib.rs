//! # flowguide-plot
//!
//! flowguide's figures as PNG bytes (plotters' bitmap backend, encoded by `image`): the
//! closed-loop track over the current, coloured by thrust; FTLE fields with their ridges; and
//! the drawing pieces the seed's figures are made of (colour maps and bars, quivers, energy
//! paths). Nothing here writes a file: callers write the bytes where they like.
//!
//! Text is drawn by plotters' pure-Rust `ab_glyph` path with the font shipped in `fonts/`
//! (DejaVu Sans, under its own licence, `fonts/LICENSE`), registered as `sans-serif` by
//! [`register_fonts`]; no system font library is used.
//!
//! | module | what it does |
//! |---|---|
//! | [`draw`] | colour maps, colour bars, quivers, energy paths, FTLE backgrounds; the track figure, several tracks side by side, the FTLE figures |
//! | [`panels`] | the seed's figures' panels: domain charts, trajectories, line charts, histograms; the PNG frame |
//! | [`figures`] | the seed's figures laid out from the panels (`flowguide plot`), and the animated GIF |

pub mod draw;
pub mod figures;
pub mod panels;

/// The font every figure's text is drawn in (DejaVu Sans; licence in `fonts/LICENSE`).
static SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the shipped font as plotters' `sans-serif` (once per process); every drawing
/// entry point calls it before its first text.
pub fn register_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, SANS)
            .unwrap_or_else(|_| panic!("the shipped DejaVu Sans is a valid TrueType font"));
    });
}

/// A figure could not be drawn or encoded.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the figure: {0}")]
pub struct PlotError(pub String);
