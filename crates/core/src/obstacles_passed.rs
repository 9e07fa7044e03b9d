//! Whether a sensor has passed the obstacles: it lies beyond the far edge of every circular
//! obstacle along the target's direction of travel.

use crate::obstacle::Obstacle;
use crate::Vec2;

/// Number of `positions` beyond every circle of `obstacles` along `direction` (any non-zero
/// vector). Walls have no far edge and are ignored.
pub fn sensors_past(positions: &[Vec2], obstacles: &[Obstacle<2>], direction: Vec2) -> usize {
    let Some(ahead) = direction.try_normalize(0.0) else {
        return 0;
    };
    let far_edge = obstacles
        .iter()
        .filter_map(|o| match o {
            Obstacle::Circle(c) => Some(c.centre.dot(&ahead) + c.radius),
            Obstacle::Wall(_) => None,
        })
        .fold(f64::NEG_INFINITY, f64::max);
    positions.iter().filter(|q| q.dot(&ahead) > far_edge).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacle::Circle;

    #[test]
    fn counts_sensors_beyond_the_far_edge() {
        let obstacles = [
            Obstacle::Circle(Circle { centre: Vec2::new(10.0, 5.0), radius: 2.0 }),
            Obstacle::Circle(Circle { centre: Vec2::new(11.0, -5.0), radius: 2.0 }),
        ];
        let q = [Vec2::new(12.5, 0.0), Vec2::new(13.5, 0.0), Vec2::new(0.0, 0.0)];
        assert_eq!(sensors_past(&q, &obstacles, Vec2::new(1.0, 0.0)), 1);
        assert_eq!(sensors_past(&q, &obstacles, Vec2::new(-1.0, 0.0)), 1);
        assert_eq!(sensors_past(&q, &obstacles, Vec2::zeros()), 0);
    }
}
