//! Colours and sizes shared by the figures.

use plotters::style::RGBColor;

/// Colours for successive series or groups.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// Obstacle fill.
pub const OBSTACLE: RGBColor = RGBColor(150, 150, 150);

/// Outline of a target's cross (drawn in its group's colour).
pub const TARGET_OUTLINE: RGBColor = RGBColor(0, 0, 0);

/// Neighbour links.
pub const EDGE: RGBColor = RGBColor(120, 160, 220);

/// Font size of axis labels.
pub const LABEL_SIZE: u32 = 18;

/// The colour of series `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The colour of the group tracking `target` and of the target itself, the same in every
/// figure and in `replay.html` ([`PALETTE_HEX`]).
pub fn group_colour(target: flock_core::TargetId) -> RGBColor {
    PALETTE[target.0 as usize % PALETTE.len()]
}

/// [`PALETTE`] as CSS colours, for `replay.html`.
pub fn palette_hex() -> Vec<String> {
    PALETTE.iter().map(|c| format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)).collect()
}

/// Lengths in figures: the paper gives positions and distances in no named unit.
pub const LENGTH_UNIT: &str = "units of length";
