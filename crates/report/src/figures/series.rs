//! Time series of velocity mismatch, connectivity and tracking error (paper Figs. 8 and 9).

use super::render_both;
use super::style::{colour, LABEL_SIZE};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One sample of a run's time series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeriesPoint {
    /// Time (s).
    pub t: f64,
    /// C(t) of the whole network.
    pub connectivity: f64,
    /// Velocity mismatch.
    pub velocity_mismatch: f64,
    /// Largest tracking error over the groups (`NaN` without a target).
    pub tracking_error: f64,
    /// Mean length of the neighbour graph's edges (`NaN` without edges): the shrinking and
    /// regrowing of the adaptive law.
    pub mean_neighbour_distance: f64,
}

/// A named series (e.g. "adaptive (32)").
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledSeries {
    /// Legend text.
    pub label: String,
    /// Samples by increasing time.
    pub points: Vec<SeriesPoint>,
}

type Metric = fn(&SeriesPoint) -> f64;

/// How a panel's vertical axis is scaled.
#[derive(Clone, Copy, PartialEq)]
enum Scale {
    /// From 0 to a little above the largest value.
    FromZero,
    /// 0 to 1.05 (connectivity).
    Unit,
    /// Around the values' range (distances near d).
    Fit,
}

const PANELS: [(&str, Metric, Scale); 4] = [
    ("velocity mismatch", |p| p.velocity_mismatch, Scale::FromZero),
    ("connectivity C(t)", |p| p.connectivity, Scale::Unit),
    ("tracking error |q̄ − q_mt|", |p| p.tracking_error, Scale::FromZero),
    ("mean neighbour distance", |p| p.mean_neighbour_distance, Scale::Fit),
];

/// Writes `<stem>.png` and `<stem>.svg`: one panel per metric over time, one line per series.
pub fn draw_series_figure(dir: &Path, stem: &str, title: &str, series: &[LabelledSeries]) -> std::io::Result<()> {
    render_both(dir, stem, (1100, 1250), true, |root| draw(root, title, series), |root| draw(root, title, series))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[LabelledSeries],
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let panels = root.split_evenly((PANELS.len(), 1));
    let t_max = series.iter().flat_map(|s| s.points.last()).map(|p| p.t).fold(0.0, f64::max).max(1e-9);
    for (area, (name, metric, scale)) in panels.iter().zip(PANELS) {
        let values = series.iter().flat_map(|s| s.points.iter().map(metric)).filter(|v| v.is_finite());
        let (min, max) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (min, max) = if min <= max { (min, max) } else { (0.0, 1.0) };
        let (lo, hi) = match scale {
            Scale::FromZero => (min.min(0.0), max * 1.05 + 1e-9),
            Scale::Unit => (0.0, 1.05),
            Scale::Fit => (min - 0.05 * (max - min) - 1e-9, max + 0.05 * (max - min) + 1e-9),
        };
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(85)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(name)
            .label_style(("sans-serif", LABEL_SIZE))
            .draw()
            .map_err(err)?;
        for (i, s) in series.iter().enumerate() {
            let c = colour(i);
            let line = LineSeries::new(
                s.points.iter().filter(|p| metric(p).is_finite()).map(|p| (p.t, metric(p))),
                c.stroke_width(2),
            );
            chart
                .draw_series(line)
                .map_err(err)?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if series.len() > 1 || !series.iter().all(|s| s.label.is_empty()) {
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .label_font(("sans-serif", LABEL_SIZE))
                .draw()
                .map_err(err)?;
        }
    }
    Ok(())
}
