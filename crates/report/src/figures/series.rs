//! Time series of velocity mismatch, connectivity and tracking error (paper Figs. 8 and 9), and
//! of every group's tracking error and size (Figs. 12(b), 12(c) and 13).

use super::render_both;
use super::style::{colour, LABEL_SIZE};
use flock_core::TargetId;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One sample of a run's time series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// One group at one sample time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GroupPoint {
    /// Time (s).
    pub t: f64,
    /// Living sensors in the group.
    pub alive: f64,
    /// `‖q̄ − q_mt‖` of the group's living sensors (`NaN` while its target is absent).
    pub tracking_error: f64,
    /// C(t) of the graph of the group's living sensors.
    pub connectivity: f64,
}

/// A group's series, named by its target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupSeries {
    /// The target id.
    pub target: TargetId,
    /// Samples by increasing time (only while the group has sensors).
    pub points: Vec<GroupPoint>,
}

type Metric<P> = fn(&P) -> f64;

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

const PANELS: [(&str, Metric<SeriesPoint>, Scale); 4] = [
    ("velocity mismatch", |p| p.velocity_mismatch, Scale::FromZero),
    ("connectivity C(t)", |p| p.connectivity, Scale::Unit),
    ("tracking error |q̄ − q_mt|", |p| p.tracking_error, Scale::FromZero),
    ("mean neighbour distance", |p| p.mean_neighbour_distance, Scale::Fit),
];

const GROUP_PANELS: [(&str, Metric<GroupPoint>, Scale); 3] = [
    ("tracking error of the group", |p| p.tracking_error, Scale::FromZero),
    ("living sensors in the group", |p| p.alive, Scale::FromZero),
    ("connectivity of the group", |p| p.connectivity, Scale::Unit),
];

/// Writes `<stem>.png` and `<stem>.svg`: one panel per metric over time, one line per series.
pub fn draw_series_figure(dir: &Path, stem: &str, title: &str, series: &[LabelledSeries]) -> std::io::Result<()> {
    let lines: Vec<(String, &[SeriesPoint])> = series.iter().map(|s| (s.label.clone(), s.points.as_slice())).collect();
    render_both(
        dir,
        stem,
        (1100, 1250),
        true,
        |root| draw(root, title, &lines, &PANELS, |p| p.t),
        |root| draw(root, title, &lines, &PANELS, |p| p.t),
    )
}

/// Writes `<stem>.png` and `<stem>.svg`: each group's tracking error, size and connectivity
/// over time, one line per group (the paper's Figs. 12(b), 12(c) and 13(b), 13(c) together).
pub fn draw_groups_figure(dir: &Path, stem: &str, title: &str, groups: &[GroupSeries]) -> std::io::Result<()> {
    let lines: Vec<(String, &[GroupPoint])> =
        groups.iter().map(|g| (format!("group {}", g.target), g.points.as_slice())).collect();
    render_both(
        dir,
        stem,
        (1100, 1000),
        true,
        |root| draw(root, title, &lines, &GROUP_PANELS, |p| p.t),
        |root| draw(root, title, &lines, &GROUP_PANELS, |p| p.t),
    )
}

fn draw<DB: DrawingBackend, P>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[(String, &[P])],
    panel_list: &[(&str, Metric<P>, Scale)],
    time: fn(&P) -> f64,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let panels = root.split_evenly((panel_list.len(), 1));
    let t_max = series.iter().flat_map(|s| s.1.last()).map(time).fold(0.0, f64::max).max(1e-9);
    for (area, &(name, metric, scale)) in panels.iter().zip(panel_list) {
        let values = series.iter().flat_map(|s| s.1.iter().map(metric)).filter(|v| v.is_finite());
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
                s.1.iter().filter(|p| metric(p).is_finite()).map(|p| (time(p), metric(p))),
                c.stroke_width(2),
            );
            chart
                .draw_series(line)
                .map_err(err)?
                .label(s.0.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        if series.len() > 1 || !series.iter().all(|s| s.0.is_empty()) {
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
