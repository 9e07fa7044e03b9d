//! Service names of a run: `flock/<run>/<kind>/<sensor>`.

use crate::config::RunId;
use flock_proto::AgentId;

/// Names the services of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    run: RunId,
}

impl ServiceNames {
    /// The names of run `run`.
    pub fn new(run: RunId) -> Self {
        Self { run }
    }

    fn name(&self, kind: &str, sensor: AgentId) -> String {
        format!("flock/{}/{kind}/{sensor}", self.run.as_str())
    }

    /// Where the world publishes sensor `id`'s observations (only that sensor subscribes).
    pub fn observation(&self, id: AgentId) -> String {
        self.name("observation", id)
    }

    /// Where sensor `id` publishes its controls: the service of its control block
    /// ([`crate::CONTROL_BLOCK`]; only the world subscribes).
    pub fn control(&self, id: AgentId) -> String {
        self.control_block(crate::control_block(id))
    }

    /// The control service of block `block`.
    pub fn control_block(&self, block: usize) -> String {
        format!("flock/{}/control/{block}", self.run.as_str())
    }

    /// The event with which the world wakes every sensor when a tick's observations are out.
    pub fn tick_event(&self) -> String {
        format!("flock/{}/tick", self.run.as_str())
    }

    /// The event with which each sensor wakes the world when its control is out (id = sensor).
    pub fn done_event(&self) -> String {
        format!("flock/{}/done", self.run.as_str())
    }

    /// Where sensor `id` publishes its beacons and protocol messages (its radio neighbours
    /// subscribe).
    pub fn beacon(&self, id: AgentId) -> String {
        self.name("beacon", id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_run_kind_and_sensor() {
        let names = ServiceNames::new(RunId::new("r1").expect("valid"));
        assert_eq!(names.beacon(AgentId(7)), "flock/r1/beacon/7");
        assert_eq!(names.observation(AgentId(0)), "flock/r1/observation/0");
        assert_eq!(names.control(AgentId(3)), "flock/r1/control/0");
        assert_eq!(names.control(AgentId(35)), "flock/r1/control/2");
    }
}
