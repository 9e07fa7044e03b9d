//! The font of the PNG figures, shipped with the crate (DejaVu Sans, see
//! `assets/DejaVuSans.LICENSE`) so figures never depend on the fonts a machine has.

static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the font as plotters' "sans-serif" once per process.
pub fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // A font that fails to parse would leave the figures without text, never fail a run.
        let _ = plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, DEJAVU_SANS);
    });
}
