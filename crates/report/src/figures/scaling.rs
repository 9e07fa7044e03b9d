//! Log-log plots of quantities against the number of sensors n, each line labelled with its
//! fitted growth exponent (the slope of log y against log n): the figures of the traffic and
//! speed studies.

use super::render_both;
use super::style::{colour, LABEL_SIZE};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One quantity measured at several n.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalingLine {
    /// Legend text; the fitted exponent is appended.
    pub label: String,
    /// `(n, value)`, by increasing n; values ≤ 0 or not finite are left out (a log scale).
    pub points: Vec<(f64, f64)>,
}

/// One panel: a vertical axis and its lines.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalingPanel {
    /// Name of the vertical axis, with its unit.
    pub axis: String,
    /// The lines.
    pub lines: Vec<ScalingLine>,
}

/// The least-squares slope of `ln y` against `ln n` over the points with positive finite
/// values: `y ∝ n^slope`. `None` with fewer than two such points or a single n.
pub fn growth_exponent(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = positive(points).map(|(n, y)| (n.ln(), y.ln())).collect();
    if logs.len() < 2 {
        return None;
    }
    let count = logs.len() as f64;
    let (mx, my) = logs.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / count, b + y / count));
    let (sxy, sxx) = logs.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx) * (y - my), b + (x - mx) * (x - mx)));
    (sxx > 0.0).then(|| sxy / sxx)
}

fn positive(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + '_ {
    points.iter().copied().filter(|&(n, y)| n > 0.0 && y > 0.0 && y.is_finite())
}

/// `label ∝ n^e` with the fitted exponent, or the label alone.
pub fn with_exponent(line: &ScalingLine) -> String {
    match growth_exponent(&line.points) {
        Some(e) => format!("{}  ∝ n^{e:.2}", line.label),
        None => line.label.clone(),
    }
}

/// A tick label of a log axis: plain from 0.01 to 9 999, else as a power of ten (`3e7`).
fn tick_label(v: f64) -> String {
    if (0.01..1e4).contains(&v.abs()) {
        format!("{}", (v * 100.0).round() / 100.0)
    } else {
        format!("{v:.0e}")
    }
}

/// Writes `<stem>.png` and `<stem>.svg`: one log-log panel per entry of `panels`, stacked.
pub fn draw_scaling_figure(dir: &Path, stem: &str, title: &str, panels: &[ScalingPanel]) -> std::io::Result<()> {
    let height = 120 + 420 * panels.len() as u32;
    render_both(dir, stem, (1100, height), true, |root| draw(root, title, panels), |root| draw(root, title, panels))
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, panels: &[ScalingPanel]) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let all: Vec<(f64, f64)> = panel.lines.iter().flat_map(|l| positive(&l.points).collect::<Vec<_>>()).collect();
        let range = |f: fn(&(f64, f64)) -> f64| {
            let (lo, hi) = all.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            if lo <= hi {
                (lo / 1.5, hi * 1.5)
            } else {
                (1.0, 10.0)
            }
        };
        let ((x0, x1), (y0, y1)) = (range(|p| p.0), range(|p| p.1));
        // Room above the data for the legend, which sits in the upper left: a tenth of a
        // decade per line of it more than the largest value.
        let (y0, y1) = (y0, y1 * 10f64.powf(0.15 * panel.lines.len() as f64 + 0.3));
        let mut chart = ChartBuilder::on(area)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(95)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("sensors n")
            .y_desc(panel.axis.as_str())
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style(("sans-serif", LABEL_SIZE))
            .draw()
            .map_err(err)?;
        for (i, line) in panel.lines.iter().enumerate() {
            let c = colour(i);
            let points: Vec<(f64, f64)> = positive(&line.points).collect();
            chart
                .draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(with_exponent(line))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart.draw_series(points.into_iter().map(|p| Circle::new(p, 4, c.filled()))).map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", LABEL_SIZE))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_exponent_of_a_power_law_is_its_power(power in -2.0f64..3.0, scale in 0.01f64..100.0) {
            let points: Vec<(f64, f64)> = [50.0, 120.0, 500.0, 2000.0].iter().map(|&n: &f64| (n, scale * n.powf(power))).collect();
            let e = growth_exponent(&points).expect("four points");
            prop_assert!((e - power).abs() < 1e-9, "{e} for n^{power}");
        }
    }

    #[test]
    fn zeros_and_single_points_have_no_exponent() {
        assert_eq!(growth_exponent(&[(50.0, 0.0), (120.0, 0.0)]), None);
        assert_eq!(growth_exponent(&[(50.0, 3.0)]), None);
        assert_eq!(growth_exponent(&[(50.0, 3.0), (50.0, 4.0)]), None);
        let e = growth_exponent(&[(10.0, 0.0), (10.0, 1.0), (100.0, 10.0)]).expect("two positive points");
        assert!((e - 1.0).abs() < 1e-12);
    }
}
