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

/// Target path.
pub const TARGET: RGBColor = RGBColor(200, 30, 30);

/// Neighbour links.
pub const EDGE: RGBColor = RGBColor(120, 160, 220);

/// Font size of axis labels.
pub const LABEL_SIZE: u32 = 18;

/// The colour of series `i`.
pub fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}
