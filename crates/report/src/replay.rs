//! `replay.html`: a self-contained animation of a run (no network, no external files): the
//! page template with the run's frames embedded as JSON.

use crate::figures::snapshots::neighbour_links;
use crate::figures::{Frame, SceneData};
use flock_core::obstacle::Obstacle;
use std::fmt::Write as _;
use std::path::Path;

static TEMPLATE: &str = include_str!("../assets/replay.html");

/// At most this many positions in one replay (frames × sensors), to keep the page small.
const MAX_POSITIONS: usize = 2_000_000;

/// At most this many frames.
const MAX_FRAMES: usize = 400;

/// How many frames of a run of `steps` ticks with `sensors` sensors the replay keeps, and
/// every how many ticks.
pub fn frame_interval(steps: u64, sensors: usize) -> u64 {
    let frames = (MAX_POSITIONS / sensors.max(1)).clamp(2, MAX_FRAMES) as u64;
    (steps / frames).max(1)
}

/// One frame of the replay and the network's connectivity then.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayFrame {
    /// The network.
    pub frame: Frame,
    /// C(t).
    pub connectivity: f64,
}

/// Writes `replay.html` into `dir`.
pub fn write_replay(dir: &Path, title: &str, scene: &SceneData, frames: &[ReplayFrame]) -> std::io::Result<()> {
    let mut json = String::with_capacity(64 * 1024);
    json.push_str("{\"title\":");
    json.push_str(&serde_json::to_string(title).map_err(std::io::Error::other)?);
    json.push_str(",\"obstacles\":[");
    let circles = scene.obstacles.iter().filter_map(|o| match o {
        Obstacle::Circle(c) => Some(c),
        Obstacle::Wall(_) => None,
    });
    for (k, c) in circles.enumerate() {
        let sep = if k > 0 { "," } else { "" };
        let _ = write!(json, "{sep}{{\"x\":{},\"y\":{},\"r\":{}}}", c.centre.x, c.centre.y, c.radius);
    }
    json.push_str("],\"walls\":[");
    let walls = scene.obstacles.iter().filter_map(|o| match o {
        Obstacle::Wall(w) => Some(w),
        Obstacle::Circle(_) => None,
    });
    for (k, w) in walls.enumerate() {
        let sep = if k > 0 { "," } else { "" };
        let (p, n) = (w.point, w.normal);
        let _ = write!(json, "{sep}{{\"x\":{},\"y\":{},\"nx\":{},\"ny\":{}}}", p.x, p.y, n.x, n.y);
    }
    json.push_str("],\"target_paths\":[");
    for (k, (_, path)) in scene.target_paths.iter().enumerate() {
        json.push_str(if k > 0 { ",[" } else { "[" });
        push_points(&mut json, path.iter().map(|p| (p.x, p.y)));
        json.push(']');
    }
    json.push_str("],\"frames\":[");
    for (k, f) in frames.iter().enumerate() {
        let frame = &f.frame;
        let _ = write!(json, "{}{{\"t\":{},\"c\":{},\"q\":[", if k > 0 { "," } else { "" }, frame.t, f.connectivity);
        push_points(&mut json, frame.q.iter().map(|p| (p.x, p.y)));
        json.push_str("],\"group\":[");
        push_list(&mut json, frame.group.iter());
        json.push_str("],\"targets\":[");
        push_points(&mut json, frame.targets.iter().map(|(_, p)| (p.x, p.y)));
        json.push_str("],\"links\":[");
        for (n, (i, j)) in neighbour_links(&frame.q, &frame.range).iter().enumerate() {
            let _ = write!(json, "{}[{i},{j}]", if n > 0 { "," } else { "" });
        }
        json.push_str("]}");
    }
    json.push_str("]}");
    // The JSON sits inside a <script> element: keep "</" out of it.
    let json = json.replace("</", "<\\/");
    std::fs::write(dir.join("replay.html"), TEMPLATE.replace("__REPLAY_DATA__", &json))
}

/// `[x,y]` pairs rounded to 0.01 (ample for a picture, and a third of the size).
fn push_points(json: &mut String, points: impl Iterator<Item = (f64, f64)>) {
    for (k, (x, y)) in points.enumerate() {
        let _ = write!(json, "{}[{:.2},{:.2}]", if k > 0 { "," } else { "" }, x, y);
    }
}

fn push_list<T: std::fmt::Display>(json: &mut String, values: impl Iterator<Item = T>) {
    for (k, v) in values.enumerate() {
        let _ = write!(json, "{}{v}", if k > 0 { "," } else { "" });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_core::obstacle::Circle;
    use flock_core::Vec2;

    #[test]
    fn embeds_valid_json_with_every_frame() {
        let dir = std::env::temp_dir().join(format!("flock-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let frame = |t: f64| Frame {
            t,
            q: vec![Vec2::new(0.0, 0.0), Vec2::new(5.0, 0.0), Vec2::new(50.0, 0.0)],
            range: vec![6.0; 3],
            group: vec![0, 0, 1],
            targets: vec![(0, Vec2::new(1.0, 2.0))],
        };
        let scene = SceneData {
            obstacles: vec![Obstacle::Circle(Circle { centre: Vec2::new(3.0, 4.0), radius: 2.0 })],
            target_paths: vec![(0, vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 2.0)])],
            frames: Vec::new(),
        };
        let frames = [
            ReplayFrame { frame: frame(0.0), connectivity: 0.5 },
            ReplayFrame { frame: frame(0.1), connectivity: 0.5 },
        ];
        write_replay(&dir, "a </script> title", &scene, &frames).expect("write");
        let html = std::fs::read_to_string(dir.join("replay.html")).expect("read");
        let _ = std::fs::remove_dir_all(&dir);
        let start = html.find("application/json\">").expect("data element") + "application/json\">".len();
        let end = start + html[start..].find("</script>").expect("end of data");
        let data: serde_json::Value = serde_json::from_str(&html[start..end]).expect("valid JSON");
        assert_eq!(data["frames"].as_array().map(|f| f.len()), Some(2));
        assert_eq!(data["frames"][1]["links"], serde_json::json!([[0, 1]]));
        assert_eq!(data["frames"][0]["group"], serde_json::json!([0, 0, 1]));
        assert_eq!(data["obstacles"][0]["r"], 2.0);
        assert_eq!(data["title"], "a </script> title");
    }

    #[test]
    fn frame_interval_bounds_the_size() {
        assert_eq!(frame_interval(1750, 50), 4);
        assert_eq!(frame_interval(10, 50), 1);
        assert!(frame_interval(1000, 100_000) >= 50);
    }
}
