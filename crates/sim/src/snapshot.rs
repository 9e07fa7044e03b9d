//! A run stopped between two ticks ([`Snapshot`]): the in-process runtime and the run loop's
//! state together. A copy of it forks the run: the fault study runs the fault-free ticks
//! before the target event once and every fault schedule on from there.

use crate::run::{RunError, RunObserver, RunState};
use crate::runtime::InProcessRuntime;
use crate::summary::RunSummary;
use flock_model::faults::FaultLayer;
use flock_model::initial::initial_states;
use flock_model::scenario::{FaultsSpec, Scenario};
use serde::{Deserialize, Serialize};

/// The whole state of an in-process run before its next tick.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Snapshot {
    state: RunState,
    runtime: InProcessRuntime,
}

impl Snapshot {
    /// `scenario` before its tick 0, with its fault schedule.
    pub fn start(scenario: &Scenario) -> Result<Self, RunError> {
        let initial = initial_states(scenario)?;
        let runtime = InProcessRuntime::new(scenario.world_config(), scenario.sensor_config(), &initial)
            .with_faults(FaultLayer::new(&scenario.faults, scenario.seed));
        Ok(Self { state: RunState::new(scenario, initial.len()), runtime })
    }

    /// The same run with each round shared among `threads` threads
    /// ([`InProcessRuntime::with_threads`]; the results do not depend on it).
    pub fn with_threads(mut self, threads: usize) -> Self {
        self.runtime = self.runtime.with_threads(threads);
        self
    }

    /// The world before the next tick.
    pub fn world(&self) -> &flock_model::World {
        self.runtime.world()
    }

    /// The next tick to run.
    pub fn next_tick(&self) -> u64 {
        self.state.next_tick()
    }

    /// Runs the ticks up to `until` (exclusive; at most to the last).
    pub fn run_until(
        &mut self,
        until: u64,
        observer: &mut dyn RunObserver,
        progress: &mut dyn FnMut(u64),
    ) -> Result<(), RunError> {
        self.state.run_until(&mut self.runtime, until, observer, progress)
    }

    /// The same run with the fault schedule `faults` (drawn from its seed, else
    /// `scenario_seed`) from the next tick on. It is the run of a scenario with those faults
    /// from the start if none of them acts before the next tick (message faults from
    /// `from_round`, crashes and partitions at their rounds).
    pub fn with_faults(mut self, faults: &FaultsSpec, scenario_seed: u64) -> Self {
        self.runtime = self.runtime.with_faults(FaultLayer::new(faults, scenario_seed));
        self
    }

    /// Runs the protocol ([`RunState::run_protocol_until`]: motion is measured only at the
    /// last tick) to the end of `scenario`, or until it has settled after the last target
    /// event `last_event` ([`RunState::skip_settled`]: the sessions, groups and violations are
    /// those of the whole run), and returns the summary.
    pub fn finish_when_settled(mut self, scenario: &Scenario, last_event: u64) -> Result<RunSummary, RunError> {
        self.state.run_until_settled(&mut self.runtime, last_event, None)?;
        Ok(self.finish(scenario))
    }

    /// The summary of the run so far.
    pub fn finish(self, scenario: &Scenario) -> RunSummary {
        self.state.finish(scenario, &self.runtime, "in-process")
    }
}
