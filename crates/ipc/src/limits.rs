//! The limits of every service of a run, in one place: iceoryx2 refuses to open a service with
//! other limits than its creator's, so every process must derive them from the same numbers.

use crate::message_port::PortLimits;
use flock_proto::Sensing;

/// Nodes a service of a run admits besides those of its ports: the launcher's, which makes
/// and holds every service of the run ([`crate::RunServices`]).
pub const LAUNCHER: usize = 1;

/// The least room a beacon service gives one message: a beacon is 94 bytes without and 162
/// with an SGGP digest, and the protocol messages of small runs fit too.
pub const MIN_ENVELOPE_BYTES: usize = 2048;

/// Largest beacon or protocol message of a run of `sensors` sensors on the wire. An SGGP count
/// names every donor sensor of its subtree (16 bytes each: id, growth key, sequence number,
/// father; 4 more if it is held), and a `Grow` every admitted one (4 bytes each), so the
/// largest grows with the network: at most 20 bytes per sensor besides 512 for the rest.
pub fn envelope_bytes(sensors: usize) -> usize {
    MIN_ENVELOPE_BYTES.max(512 + 20 * sensors)
}

/// A sensor's observation service in a run of `n` sensors, `targets` targets and `obstacles`
/// obstacles: the world publishes, the sensor subscribes. Four samples buffered (lock-step
/// needs one; under real-time pace the sensor takes the newest). The size bound holds every
/// observation: fixed fields, every target, every obstacle, and a radio list of all others
/// (with their positions and velocities under [`Sensing::Ideal`]).
pub fn observation_limits(n: usize, targets: usize, obstacles: usize, sensing: Sensing) -> PortLimits {
    let per_neighbour = match sensing {
        Sensing::Beacon => 4,
        Sensing::Ideal => 4 + 32,
    };
    let max_message_bytes = 136 + 40 * targets + 40 * obstacles + per_neighbour * n;
    PortLimits { max_publishers: 1, max_subscribers: 1, max_nodes: 2 + LAUNCHER, buffer: 4, max_message_bytes }
}

/// A sensor's beacon service in a run of `sensors` sensors when at most `listeners` sensors
/// listen to one sensor at once: the sensor publishes, they subscribe; two rounds of envelopes
/// buffered (a beacon and at most [`flock_proto::sggp::messages::MAX_PER_ROUND`] protocol
/// messages per round; the sensor drains every round, and a neighbour is at most one round
/// ahead), each of up to [`envelope_bytes`]. Every send visits each subscriber slot, so the
/// limit is kept near what the run needs ([`listener_limit`]): 1.8 µs per send at 32, 3.3 µs
/// at 64 (measured here). The segment is sized for the largest message once; memory is taken
/// only where messages are written.
pub fn beacon_limits(listeners: usize, sensors: usize) -> PortLimits {
    let subscribers = listeners.max(1);
    PortLimits {
        max_publishers: 1,
        max_subscribers: subscribers,
        max_nodes: subscribers + 1 + LAUNCHER,
        buffer: 2 * (1 + flock_proto::sggp::messages::MAX_PER_ROUND),
        max_message_bytes: envelope_bytes(sensors),
    }
}

/// The listener limit of a run of `n` sensors whose densest radio neighbourhood at the start has
/// `most_neighbours` sensors: three times that plus 16 (flocks compress in gaps, and ports
/// linger after a neighbour left: 23 listeners of one sensor were seen in the narrow gap,
/// which starts with at most 7 neighbours), at least 32, at most `n − 1`.
pub fn listener_limit(n: usize, most_neighbours: usize) -> usize {
    (3 * most_neighbours + 16).max(32).min(n.saturating_sub(1)).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use flock_proto::AgentId;
    use flock_proto::TargetId;

    #[test]
    fn the_listener_limit_follows_the_density_within_bounds() {
        assert_eq!(listener_limit(120, 6), 34);
        assert_eq!(listener_limit(120, 2), 32);
        assert_eq!(listener_limit(10, 6), 9);
        assert_eq!(listener_limit(500, 60), 196);
        assert_eq!(beacon_limits(20, 120).max_subscribers, 20);
    }

    #[test]
    fn the_observation_bound_holds_the_largest_observation() {
        use flock_core::obstacle::{Circle, Obstacle};
        use flock_proto::{codec, Observation, SensedNeighbour, SensedTarget};
        let (n, targets, obstacles) = (300, 3, 5);
        let mut obs = Observation {
            targets: vec![SensedTarget { id: TargetId(1), q: Default::default(), p: Default::default() }; targets],
            obstacles: vec![Obstacle::Circle(Circle { centre: Default::default(), radius: 1.0 }); obstacles],
            radio: AgentId::all(n - 1).collect(),
            assignment: Some(TargetId(2)),
            ..Observation::default()
        };
        assert!(
            codec::encoded_len(&obs) <= observation_limits(n, targets, obstacles, Sensing::Beacon).max_message_bytes
        );
        obs.sensed = vec![SensedNeighbour::default(); n - 1];
        assert!(
            codec::encoded_len(&obs) <= observation_limits(n, targets, obstacles, Sensing::Ideal).max_message_bytes
        );
    }

    /// The largest protocol messages of a run fit its beacon services: a count naming every
    /// sensor of the run as a member, each held and with a father, with arrivals, and a `Grow`
    /// admitting every sensor with the most sons.
    #[test]
    fn the_envelope_bound_holds_the_largest_protocol_messages() {
        use flock_proto::sggp::messages::{Count, Grow, ProtocolMessage, MAX_SONS};
        use flock_proto::sggp::tally::{Key, Member, Side, Tally};
        use flock_proto::sggp::{SessionId, TargetSet};
        use flock_proto::{codec, Body, Destination, Envelope};
        let session = SessionId {
            epoch: u64::MAX,
            step: u16::MAX,
            part: u16::MAX,
            donor: TargetId(u32::MAX),
            receiver: TargetId(u32::MAX),
            before: TargetSet(u64::MAX),
        };
        for n in [1, 10, 120, 500, 2000] {
            let ids: Vec<AgentId> = AgentId::all(n).collect();
            let member =
                |id| Member { id, key: Key::new(i16::MIN, Side::Lower, u16::MAX), seq: u16::MAX, father: Some(id) };
            let tally = Tally {
                members: ids.iter().map(|&id| member(id)).collect(),
                held: ids.clone(),
                earlier_win: true,
                came_by: vec![((u64::MAX, u16::MAX), TargetId(u32::MAX)); 8],
                ..Tally::default()
            };
            let count = Count {
                session,
                attempt: u16::MAX,
                round: u64::MAX,
                seed: ids[0],
                anchor: ids[0],
                seq: u16::MAX,
                tally,
            };
            let grow = Grow {
                session,
                attempt: u16::MAX,
                round: u64::MAX,
                seed: ids[0],
                admitted: ids.clone(),
                sons: vec![AgentId(u32::MAX); MAX_SONS],
            };
            for message in [ProtocolMessage::Count(count), ProtocolMessage::Grow(grow)] {
                let envelope =
                    Envelope { from: AgentId(u32::MAX), to: Destination::To(ids[0]), body: Body::Protocol(message) };
                let bytes = codec::encoded_len(&envelope);
                assert!(bytes <= envelope_bytes(n), "{bytes} bytes at n = {n}, bound {}", envelope_bytes(n));
            }
        }
    }
}
