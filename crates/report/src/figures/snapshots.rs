//! Snapshots of the network among the obstacles along the target's path (paper Figs. 6/7):
//! an overview with every instant, and a close-up of each instant below it.

use super::render_both;
use super::style::{group_colour, EDGE, LABEL_SIZE, LENGTH_UNIT, OBSTACLE, TARGET_OUTLINE};
use flock_core::grid::SpatialGrid;
use flock_core::obstacle::{Obstacle, Wall};
use flock_core::{TargetId, Vec2};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The network at one instant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Time (s).
    pub t: f64,
    /// Positions by sensor id.
    pub q: Vec<Vec2>,
    /// Active range of each sensor (for the drawn links).
    pub range: Vec<f64>,
    /// Group (target id) of each sensor (for the colour).
    pub group: Vec<TargetId>,
    /// Targets present: `(id, position)`.
    pub targets: Vec<(TargetId, Vec2)>,
}

/// What the snapshot figure shows besides the frames.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneData {
    /// Obstacles.
    pub obstacles: Vec<Obstacle<2>>,
    /// Sampled path of each target: `(id, points)`.
    pub target_paths: Vec<(TargetId, Vec<Vec2>)>,
    /// The instants.
    pub frames: Vec<Frame>,
}

/// The pairs `(i, j)`, `i < j`, of sensors linked in the neighbour graph: within the larger of
/// their two active ranges (the same graph as the connectivity metric).
pub fn neighbour_links(q: &[Vec2], range: &[f64]) -> Vec<(u32, u32)> {
    let max_range = range.iter().cloned().fold(0.0, f64::max);
    let mut grid = SpatialGrid::new();
    grid.rebuild(q, max_range.max(1e-9));
    let mut links = Vec::new();
    for i in 0..q.len() {
        grid.for_each_within(&q[i], i, max_range, |j, d2| {
            if j > i && d2.sqrt() <= range[i].max(range[j]) {
                links.push((i as u32, j as u32));
            }
        });
    }
    links.sort_unstable();
    links
}

/// The part of the wall's line inside the box `lo..hi`, if any.
pub fn wall_segment(wall: &Wall<2>, lo: Vec2, hi: Vec2) -> Option<(Vec2, Vec2)> {
    let direction = Vec2::new(-wall.normal.y, wall.normal.x);
    let (mut from, mut to) = (f64::NEG_INFINITY, f64::INFINITY);
    for axis in 0..2 {
        let (p, d) = (wall.point[axis], direction[axis]);
        if d == 0.0 {
            if p < lo[axis] || p > hi[axis] {
                return None;
            }
        } else {
            let (a, b) = ((lo[axis] - p) / d, (hi[axis] - p) / d);
            from = from.max(a.min(b));
            to = to.min(a.max(b));
        }
    }
    (from <= to).then(|| (wall.point + direction * from, wall.point + direction * to))
}

/// Writes `<stem>.png` and, for at most [`MAX_SVG_SENSORS`] sensors, `<stem>.svg`.
pub fn draw_snapshot_figure(dir: &Path, stem: &str, title: &str, scene: &SceneData) -> std::io::Result<()> {
    let sensors = scene.frames.first().map_or(0, |f| f.q.len());
    let svg = sensors <= MAX_SVG_SENSORS;
    render_both(dir, stem, (1600, 1100), svg, |root| draw(root, title, scene), |root| draw(root, title, scene))
}

/// Above this many sensors the snapshot figure is written as PNG only (its SVG would hold
/// every sensor and link of every instant twice, tens of megabytes).
pub const MAX_SVG_SENSORS: usize = 5_000;

type Bounds = (Vec2, Vec2);

fn bounds_of(points: impl Iterator<Item = Vec2>) -> Option<Bounds> {
    points.fold(None, |acc, p| match acc {
        None => Some((p, p)),
        Some((lo, hi)) => Some((lo.inf(&p), hi.sup(&p))),
    })
}

/// Widens `b` by `margin` and to the aspect ratio `width/height` of the panel, so that
/// circles look round.
fn fit(b: Bounds, margin: f64, aspect: f64) -> Bounds {
    let (mut lo, mut hi) = (b.0 - Vec2::repeat(margin), b.1 + Vec2::repeat(margin));
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    if w / h > aspect {
        let extra = (w / aspect - h) / 2.0;
        lo.y -= extra;
        hi.y += extra;
    } else {
        let extra = (h * aspect - w) / 2.0;
        lo.x -= extra;
        hi.x += extra;
    }
    (lo, hi)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, scene: &SceneData) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let (strip, root) = root.split_vertically(LEGEND_HEIGHT);
    legend(&strip, scene)?;
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let everything = scene
        .frames
        .iter()
        .flat_map(|f| f.q.iter().copied())
        .chain(scene.target_paths.iter().flat_map(|(_, p)| p.iter().copied()))
        .chain(scene.obstacles.iter().filter_map(|o| match o {
            Obstacle::Circle(c) => Some(c.centre),
            Obstacle::Wall(_) => None,
        }));
    let Some(all) = bounds_of(everything) else {
        return Ok(());
    };
    let (w, h) = top.dim_in_pixel();
    let caption = "overview: the network at each instant of the close-ups below";
    panel(&top, scene, &scene.frames, fit(all, 10.0, (w as f64 - 100.0) / (h as f64 - 80.0)), caption)?;
    if scene.frames.is_empty() {
        return Ok(());
    }
    let cells = bottom.split_evenly((1, scene.frames.len()));
    for (cell, frame) in cells.iter().zip(&scene.frames) {
        let Some(b) = bounds_of(frame.q.iter().copied()) else {
            continue;
        };
        let (w, h) = cell.dim_in_pixel();
        let view = fit(b, 8.0, (w as f64 - 100.0) / (h as f64 - 80.0));
        panel(cell, scene, std::slice::from_ref(frame), view, &format!("t = {:.2} s", frame.t))?;
    }
    Ok(())
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scene: &SceneData,
    frames: &[Frame],
    (lo, hi): Bounds,
    caption: &str,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", LABEL_SIZE + 2))
        .margin(8)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(5)
        .y_labels(6)
        .x_desc(format!("x ({LENGTH_UNIT})"))
        .y_desc("y")
        .label_style(("sans-serif", LABEL_SIZE - 4))
        .axis_desc_style(("sans-serif", LABEL_SIZE - 2))
        .draw()
        .map_err(err)?;
    // Plotters clamps shapes outside the view onto its border: draw only what is visible.
    let visible = |p: &Vec2, margin: f64| {
        p.x >= lo.x - margin && p.x <= hi.x + margin && p.y >= lo.y - margin && p.y <= hi.y + margin
    };
    for obstacle in &scene.obstacles {
        match obstacle {
            Obstacle::Circle(c) => {
                if !visible(&c.centre, c.radius) {
                    continue;
                }
                let outline: Vec<(f64, f64)> = (0..96)
                    .map(|k| {
                        let a = k as f64 / 96.0 * std::f64::consts::TAU;
                        (c.centre.x + c.radius * a.cos(), c.centre.y + c.radius * a.sin())
                    })
                    .collect();
                chart.draw_series(std::iter::once(Polygon::new(outline, OBSTACLE.filled()))).map_err(err)?;
            }
            Obstacle::Wall(w) => {
                if let Some((a, b)) = wall_segment(w, lo, hi) {
                    let line = PathElement::new(vec![(a.x, a.y), (b.x, b.y)], OBSTACLE.stroke_width(4));
                    chart.draw_series(std::iter::once(line)).map_err(err)?;
                }
            }
        }
    }
    for (id, path) in &scene.target_paths {
        let shown = path.iter().filter(|p| visible(p, 0.0)).map(|p| (p.x, p.y));
        chart.draw_series(LineSeries::new(shown, group_colour(*id).mix(0.6).stroke_width(1))).map_err(err)?;
    }
    for frame in frames {
        let links = neighbour_links(&frame.q, &frame.range);
        let segment = |&(i, j): &(u32, u32)| {
            let (a, b) = (frame.q[i as usize], frame.q[j as usize]);
            PathElement::new(vec![(a.x, a.y), (b.x, b.y)], EDGE.stroke_width(1))
        };
        chart.draw_series(links.iter().map(segment)).map_err(err)?;
        chart
            .draw_series(
                frame.q.iter().zip(&frame.group).map(|(q, &g)| Circle::new((q.x, q.y), 3, group_colour(g).filled())),
            )
            .map_err(err)?;
        // A target outside the view is not drawn (plotters would put it on the border).
        let targets: Vec<&(TargetId, Vec2)> = frame.targets.iter().filter(|(_, q)| visible(q, 0.0)).collect();
        chart
            .draw_series(targets.iter().map(|(_, q)| Cross::new((q.x, q.y), 8, TARGET_OUTLINE.stroke_width(5))))
            .map_err(err)?;
        chart
            .draw_series(targets.iter().map(|(id, q)| Cross::new((q.x, q.y), 7, group_colour(*id).stroke_width(3))))
            .map_err(err)?;
    }
    if frames.len() > 1 {
        // Which cluster is which instant: its time above it.
        for frame in frames {
            let Some((b_lo, b_hi)) = bounds_of(frame.q.iter().copied()) else { continue };
            let at = ((b_lo.x + b_hi.x) / 2.0, b_hi.y);
            let label = Text::new(
                format!("t = {:.2} s", frame.t),
                at,
                ("sans-serif", LABEL_SIZE - 2).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Bottom)),
            );
            chart.draw_series(std::iter::once(label)).map_err(err)?;
        }
    }
    Ok(())
}

/// Height of the legend strip between the title and the panels (px).
const LEGEND_HEIGHT: u32 = 36;

/// The legend, in a strip of its own above the panels so that it covers no data: a dot per
/// group in its colour, the targets' crosses, the links, the obstacles.
fn legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, scene: &SceneData) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let mut groups: Vec<TargetId> = scene.frames.iter().flat_map(|f| f.group.iter().copied()).collect();
    groups.sort_unstable();
    groups.dedup();
    let font = ("sans-serif", LABEL_SIZE - 2).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    let y = LEGEND_HEIGHT as i32 / 2;
    let mut x = 60;
    let entry = |x: &mut i32, text: String| -> Result<(), String> {
        area.draw(&Text::new(text.clone(), (*x + 14, y), font.clone())).map_err(err)?;
        *x += 14 + (text.chars().count() as i32) * (LABEL_SIZE as i32 - 2) * 55 / 100 + 30;
        Ok(())
    };
    for g in groups {
        area.draw(&Circle::new((x, y), 5, group_colour(g).filled())).map_err(err)?;
        entry(&mut x, format!("group of target {g}"))?;
    }
    area.draw(&Cross::new((x, y), 7, TARGET_OUTLINE.stroke_width(3))).map_err(err)?;
    entry(&mut x, "target (its group's colour), with its path".to_string())?;
    area.draw(&PathElement::new(vec![(x - 8, y), (x + 8, y)], EDGE.stroke_width(2))).map_err(err)?;
    entry(&mut x, "neighbours in range".to_string())?;
    if !scene.obstacles.is_empty() {
        area.draw(&Rectangle::new([(x - 7, y - 7), (x + 7, y + 7)], OBSTACLE.filled())).map_err(err)?;
        entry(&mut x, "obstacle".to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_segments_are_clipped_to_the_view() {
        let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(10.0, 10.0));
        let horizontal = Wall { point: Vec2::new(3.0, 4.0), normal: Vec2::new(0.0, 1.0) };
        let (a, b) = wall_segment(&horizontal, lo, hi).expect("crosses the view");
        assert!((a.y - 4.0).abs() < 1e-12 && (b.y - 4.0).abs() < 1e-12);
        assert!(((a.x - b.x).abs() - 10.0).abs() < 1e-12);
        let diagonal = Wall { point: Vec2::new(5.0, 5.0), normal: Vec2::new(1.0, 1.0).normalize() };
        let (a, b) = wall_segment(&diagonal, lo, hi).expect("crosses the view");
        assert!(((a - b).norm() - 200f64.sqrt()).abs() < 1e-9);
        let outside = Wall { point: Vec2::new(3.0, 40.0), normal: Vec2::new(0.0, 1.0) };
        assert!(wall_segment(&outside, lo, hi).is_none());
    }
}
