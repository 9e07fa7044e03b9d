//! Figures of a run (PNG and SVG): network snapshots in the style of the paper's Figs. 6/7,
//! and time series of connectivity, velocity mismatch and tracking error (Figs. 8/9).

mod font;
pub mod scaling;
pub mod series;
pub mod snapshots;
mod style;

pub use scaling::{draw_scaling_figure, growth_exponent, ScalingLine, ScalingPanel};
pub use series::{draw_groups_figure, draw_series_figure, GroupPoint, GroupSeries, LabelledSeries, SeriesPoint};
pub use snapshots::{draw_snapshot_figure, neighbour_links, Frame, SceneData};
pub use style::{group_colour, palette_hex};

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Renders `draw` into `<stem>.png` and, when `svg`, into `<stem>.svg` in `dir`.
pub(crate) fn render_both(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    svg: bool,
    draw: impl Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
    draw_svg: impl Fn(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> std::io::Result<()> {
    font::register();
    let png = dir.join(format!("{stem}.png"));
    let svg_path = dir.join(format!("{stem}.svg"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| std::io::Error::other(format!("{}: {e:?}", png.display())))?;
        draw(&root).map_err(|e| std::io::Error::other(format!("{}: {e}", png.display())))?;
        root.present().map_err(|e| std::io::Error::other(format!("{}: {e:?}", png.display())))?;
    }
    if svg {
        let root = SVGBackend::new(&svg_path, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| std::io::Error::other(format!("{}: {e:?}", svg_path.display())))?;
        draw_svg(&root).map_err(|e| std::io::Error::other(format!("{}: {e}", svg_path.display())))?;
        root.present().map_err(|e| std::io::Error::other(format!("{}: {e:?}", svg_path.display())))?;
    }
    Ok(())
}
