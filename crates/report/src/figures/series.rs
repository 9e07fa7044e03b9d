//! Time series of velocity mismatch, connectivity and tracking error (paper Figs. 8 and 9), and
//! of every group's tracking error and size (Figs. 12(b), 12(c) and 13).

use super::render_both;
use super::style::{colour, group_colour, LABEL_SIZE};
use flock_core::TargetId;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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

/// The panels of the time-series figure: what each shows (and in what unit), its metric, its scale.
const PANELS: [(&str, Metric<SeriesPoint>, Scale); 4] = [
    ("velocity mismatch (units²/s²)", |p| p.velocity_mismatch, Scale::FromZero),
    ("C(t), whole network", |p| p.connectivity, Scale::Unit),
    ("tracking error, largest over groups (units)", |p| p.tracking_error, Scale::FromZero),
    ("mean neighbour distance (units)", |p| p.mean_neighbour_distance, Scale::Fit),
];

const GROUP_PANELS: [(&str, Metric<GroupPoint>, Scale); 3] = [
    ("tracking error of the group (units)", |p| p.tracking_error, Scale::FromZero),
    ("living sensors in the group", |p| p.alive, Scale::FromZero),
    ("C(t) of the group", |p| p.connectivity, Scale::Unit),
];

/// Writes `<stem>.png` and `<stem>.svg`: one panel per metric over time, one line per series.
pub fn draw_series_figure(dir: &Path, stem: &str, title: &str, series: &[LabelledSeries]) -> std::io::Result<()> {
    let lines: Vec<Line<'_, SeriesPoint>> =
        series.iter().enumerate().map(|(i, s)| (s.label.clone(), colour(i), s.points.as_slice())).collect();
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
    let lines: Vec<Line<'_, GroupPoint>> = groups
        .iter()
        .map(|g| (format!("group of target {}", g.target), group_colour(g.target), g.points.as_slice()))
        .collect();
    render_both(
        dir,
        stem,
        (1100, 1000),
        true,
        |root| draw(root, title, &lines, &GROUP_PANELS, |p| p.t),
        |root| draw(root, title, &lines, &GROUP_PANELS, |p| p.t),
    )
}

/// A line of a figure: its legend text, its colour, its samples.
type Line<'a, P> = (String, RGBColor, &'a [P]);

/// Height of the legend strip above the panels (px).
const LEGEND_HEIGHT: u32 = 34;

fn draw<DB: DrawingBackend, P>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    series: &[Line<'_, P>],
    panel_list: &[(&str, Metric<P>, Scale)],
    time: fn(&P) -> f64,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let labelled = series.iter().any(|s| !s.0.is_empty());
    let root = if labelled {
        // The legend in a strip of its own, so that it covers no data.
        let (strip, rest) = root.split_vertically(LEGEND_HEIGHT);
        let font = ("sans-serif", LABEL_SIZE).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        let (mut x, y) = (100, LEGEND_HEIGHT as i32 / 2);
        for (label, c, _) in series {
            strip.draw(&PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))).map_err(err)?;
            strip.draw(&Text::new(label.clone(), (x + 30, y), font.clone())).map_err(err)?;
            x += 30 + label.chars().count() as i32 * LABEL_SIZE as i32 * 55 / 100 + 40;
        }
        rest
    } else {
        root
    };
    let panels = root.split_evenly((panel_list.len(), 1));
    let t_max = series.iter().flat_map(|s| s.2.last()).map(time).fold(0.0, f64::max).max(1e-9);
    for (area, &(name, metric, scale)) in panels.iter().zip(panel_list) {
        let values = series.iter().flat_map(|s| s.2.iter().map(metric)).filter(|v| v.is_finite());
        let (min, max) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (min, max) = if min <= max { (min, max) } else { (0.0, 1.0) };
        let (lo, hi) = match scale {
            Scale::FromZero => (min.min(0.0), max * 1.05 + 1e-9),
            Scale::Unit => (0.0, 1.05),
            Scale::Fit => (min - 0.05 * (max - min) - 1e-9, max + 0.05 * (max - min) + 1e-9),
        };
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .caption(name, ("sans-serif", LABEL_SIZE + 1))
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(err)?;
        chart.configure_mesh().x_desc("t (s)").label_style(("sans-serif", LABEL_SIZE)).draw().map_err(err)?;
        for (_, c, points) in series {
            let line = LineSeries::new(
                points.iter().filter(|p| metric(p).is_finite()).map(|p| (time(p), metric(p))),
                c.stroke_width(2),
            );
            chart.draw_series(line).map_err(err)?;
        }
    }
    Ok(())
}
