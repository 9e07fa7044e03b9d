//! `replay.html`: a self-contained animation of a run (no network, no external files): the
//! page template with the run's frames embedded as JSON.

use crate::figures::snapshots::neighbour_links;
use crate::figures::{Frame, SceneData};
use flock_core::obstacle::Obstacle;
use flock_core::{TargetId, Vec2};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

static TEMPLATE: &str = include_str!("../assets/replay.html");

/// At most this many positions in one replay (frames × sensors), to keep the page small
/// (about 50 bytes per position with its links, so about 10 MB).
const MAX_POSITIONS: usize = 200_000;

/// At most this many frames.
const MAX_FRAMES: usize = 400;

/// How many frames of a run of `steps` ticks with `sensors` sensors the replay keeps, and
/// every how many ticks.
pub fn frame_interval(steps: u64, sensors: usize) -> u64 {
    let frames = (MAX_POSITIONS / sensors.max(1)).clamp(2, MAX_FRAMES) as u64;
    steps.div_ceil(frames).max(1)
}

/// One frame of the replay and the network's connectivity then.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayFrame {
    /// The network.
    pub frame: Frame,
    /// C(t) of the whole network.
    pub connectivity: f64,
    /// Every group with sensors then.
    #[serde(default)]
    pub groups: Vec<ReplayGroup>,
}

/// A group in a frame of the replay.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReplayGroup {
    /// The target it tracks.
    pub target: TargetId,
    /// Its living sensors.
    pub alive: usize,
    /// C(t) of the graph of its living sensors.
    pub connectivity: f64,
}

/// Writes `replay.html` into `dir`.
pub fn write_replay(dir: &Path, title: &str, scene: &SceneData, frames: &[ReplayFrame]) -> std::io::Result<()> {
    let circles = scene.obstacles.iter().filter_map(|o| match o {
        Obstacle::Circle(c) => Some(format!("{{\"x\":{},\"y\":{},\"r\":{}}}", c.centre.x, c.centre.y, c.radius)),
        Obstacle::Wall(_) => None,
    });
    let walls = scene.obstacles.iter().filter_map(|o| match o {
        Obstacle::Wall(w) => {
            let (p, n) = (w.point, w.normal);
            Some(format!("{{\"x\":{},\"y\":{},\"nx\":{},\"ny\":{}}}", p.x, p.y, n.x, n.y))
        }
        Obstacle::Circle(_) => None,
    });
    let paths =
        scene.target_paths.iter().map(|(id, path)| format!("{{\"target\":{id},\"points\":[{}]}}", points(path.iter())));
    let frames = frames.iter().map(|f| {
        let frame = &f.frame;
        let links = neighbour_links(&frame.q, &frame.range);
        let targets = frame.targets.iter().map(|(id, q)| format!("{{\"target\":{id},\"q\":[{:.2},{:.2}]}}", q.x, q.y));
        let groups = f
            .groups
            .iter()
            .map(|g| format!("{{\"target\":{},\"alive\":{},\"c\":{}}}", g.target, g.alive, g.connectivity));
        format!(
            "{{\"t\":{},\"c\":{},\"q\":[{}],\"group\":[{}],\"targets\":[{}],\"groups\":[{}],\"links\":[{}]}}",
            frame.t,
            f.connectivity,
            points(frame.q.iter()),
            joined(frame.group.iter()),
            joined(targets),
            joined(groups),
            joined(links.iter().map(|(i, j)| format!("[{i},{j}]"))),
        )
    });
    let palette = crate::figures::palette_hex();
    let json = format!(
        "{{\"title\":{},\"palette\":{},\"obstacles\":[{}],\"walls\":[{}],\"target_paths\":[{}],\"frames\":[{}]}}",
        serde_json::to_string(title).map_err(std::io::Error::other)?,
        serde_json::to_string(&palette).map_err(std::io::Error::other)?,
        joined(circles),
        joined(walls),
        joined(paths),
        joined(frames),
    );
    // The JSON sits inside a <script> element: keep "</" out of it.
    let json = json.replace("</", "<\\/");
    std::fs::write(dir.join("replay.html"), TEMPLATE.replace("__REPLAY_DATA__", &json))
}

/// `[x,y]` pairs rounded to 0.01 (ample for a picture, and a third of the size).
fn points<'a>(points: impl Iterator<Item = &'a Vec2>) -> String {
    joined(points.map(|p| format!("[{:.2},{:.2}]", p.x, p.y)))
}

/// The items separated by commas.
fn joined<T: std::fmt::Display>(items: impl Iterator<Item = T>) -> String {
    let mut out = String::new();
    for (k, item) in items.enumerate() {
        if k > 0 {
            out.push(',');
        }
        let _ = write!(out, "{item}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_core::obstacle::Circle;

    #[test]
    fn embeds_valid_json_with_every_frame() {
        let dir = std::env::temp_dir().join(format!("flock-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let frame = |t: f64| Frame {
            t,
            q: vec![Vec2::new(0.0, 0.0), Vec2::new(5.0, 0.0), Vec2::new(50.0, 0.0)],
            range: vec![6.0; 3],
            group: vec![TargetId(0), TargetId(0), TargetId(1)],
            targets: vec![(TargetId(0), Vec2::new(1.0, 2.0))],
        };
        let scene = SceneData {
            obstacles: vec![Obstacle::Circle(Circle { centre: Vec2::new(3.0, 4.0), radius: 2.0 })],
            target_paths: vec![(TargetId(0), vec![Vec2::new(0.0, 0.0), Vec2::new(1.0, 2.0)])],
            frames: Vec::new(),
        };
        let groups = vec![
            ReplayGroup { target: TargetId(0), alive: 2, connectivity: 1.0 },
            ReplayGroup { target: TargetId(1), alive: 1, connectivity: 1.0 },
        ];
        let frames = [
            ReplayFrame { frame: frame(0.0), connectivity: 0.5, groups: groups.clone() },
            ReplayFrame { frame: frame(0.1), connectivity: 0.5, groups },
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
        let group = &data["frames"][0]["groups"][1];
        assert_eq!(
            (group["target"].as_u64(), group["alive"].as_u64(), group["c"].as_f64()),
            (Some(1), Some(1), Some(1.0))
        );
        assert_eq!(data["frames"][0]["targets"][0], serde_json::json!({"target": 0, "q": [1.0, 2.0]}));
        assert_eq!(data["target_paths"][0]["target"], 0);
        assert_eq!(data["palette"][1], "#d62728");
        assert_eq!(data["title"], "a </script> title");
    }

    #[test]
    fn frame_interval_bounds_the_size() {
        assert_eq!(frame_interval(1750, 50), 5);
        assert_eq!(frame_interval(10, 50), 1);
        assert_eq!(frame_interval(1000, 100_000), 500);
        // Never more frames than the cap allows (ticks 0..=steps, every interval-th).
        for (steps, sensors) in [(1750, 50), (50, 20_000), (999, 1_000)] {
            let frames = steps / frame_interval(steps, sensors) + 1;
            assert!(frames as usize * sensors <= MAX_POSITIONS + sensors, "{steps} {sensors}");
        }
    }
}
