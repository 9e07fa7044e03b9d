//! A sensor process that misbehaves as the scenario's `[[faults.processes]]` says: it sends
//! garbage, forgeries or floods on its own ports, or takes longer for its step, besides doing
//! its honest work. (`hang` is done to the process by the world; `ignore-sigterm` is only a
//! signal disposition, [`Misbehaviour::ignores_sigterm`].) Its bytes are drawn from the
//! scenario's seed, the sensor and the round, so a misbehaviour replays.

use flock_core::draws::Draws;
use flock_ipc::{ControlPublisher, ControlSample, EnvelopePublisher, PortError, ServiceNames};
use flock_model::faults::Misbehaved;
use flock_model::scenario::{ProcessFaultKind, ProcessFaultSpec, Scenario};
use flock_proto::{AgentId, Body, Envelope, MessageKind};
use iceoryx2::prelude::*;

/// The process faults of one sensor process.
pub struct Misbehaviour {
    id: AgentId,
    seed: u64,
    faults: Vec<ProcessFaultSpec>,
    /// The subscriber limit of every beacon service of the run (a service opens only with its
    /// creator's limits).
    limits: flock_ipc::PortLimits,
    did: Misbehaved,
    tried_foreign_port: bool,
}

impl Misbehaviour {
    /// The process faults sensor `id`'s process commits in `scenario` (every kind but `hang`),
    /// in a run whose beacon services have limits `limits`; `None` if it has none.
    pub fn new(scenario: &Scenario, id: AgentId, limits: flock_ipc::PortLimits) -> Option<Self> {
        let faults: Vec<ProcessFaultSpec> =
            scenario.faults.of_process(id).filter(|f| f.kind != ProcessFaultKind::Hang).copied().collect();
        (!faults.is_empty()).then(|| Self {
            id,
            seed: scenario.seed,
            faults,
            limits,
            did: Misbehaved::default(),
            tried_foreign_port: false,
        })
    }

    /// Whether the process is to ignore SIGTERM.
    pub fn ignores_sigterm(&self) -> bool {
        self.faults.iter().any(|f| f.kind == ProcessFaultKind::IgnoreSigterm)
    }

    /// The fault of `kind` if it acts in `round`.
    fn acting(&self, kind: ProcessFaultKind, round: u64) -> Option<ProcessFaultSpec> {
        self.faults.iter().find(|f| f.kind == kind && f.acts_in(round)).copied()
    }

    /// The draws of `round` for `what` (distinct streams for distinct uses).
    fn draws(&self, round: u64, what: u64) -> Draws {
        let mut d = Draws(self.seed ^ (self.id.0 as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93));
        Draws(d.next_u64() ^ round.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ what)
    }

    /// After the sensor's own messages of `round` (`outbox`): garbage, forgeries and floods on
    /// its beacon port.
    pub fn after_messages(
        &mut self,
        round: u64,
        outbox: &[Envelope],
        beacon: &mut EnvelopePublisher,
        node: &Node<ipc::Service>,
        names: &ServiceNames,
    ) -> Result<(), PortError> {
        if let Some(f) = self.acting(ProcessFaultKind::Garbage, round) {
            let mut d = self.draws(round, 1);
            for k in 0..f.per_round() {
                // The first sample is as large as the port allows; the others of random sizes.
                let max = self.limits.max_message_bytes;
                let len = if k == 0 { max } else { 1 + d.below(max as u64) as usize };
                let bytes: Vec<u8> = (0..len).map(|_| d.next_u64() as u8).collect();
                beacon.send_bytes(&bytes)?;
                self.did.garbage_samples += 1;
            }
            let max = self.limits.max_message_bytes;
            let oversized = vec![0xA5u8; max + 1 + d.below(3 * max as u64) as usize];
            match beacon.send_bytes(&oversized) {
                Ok(_) => tracing::error!(bytes = oversized.len(), "an oversized sample was sent"),
                Err(_) => self.did.oversized_refused += 1,
            }
        }
        if let Some(f) = self.acting(ProcessFaultKind::Forge, round) {
            let claims = f.claims.unwrap_or(self.id);
            // Its own messages of the round in turn (a beacon, and protocol messages if any).
            for envelope in outbox.iter().cycle().take(f.per_round() as usize) {
                beacon.send(&forge(envelope, claims))?;
                self.did.forged += 1;
                self.did.forged_protocol += u64::from(envelope.kind() != MessageKind::Beacon);
            }
            if !self.tried_foreign_port {
                self.tried_foreign_port = true;
                self.try_foreign_port(claims, node, names, outbox);
            }
        }
        if let Some(f) = self.acting(ProcessFaultKind::Flood, round) {
            if let Some(own) = outbox.iter().find(|e| e.kind() == MessageKind::Beacon) {
                for _ in 0..f.per_round() {
                    beacon.send(own)?;
                    self.did.flood_beacons += 1;
                }
            }
        }
        Ok(())
    }

    /// Tries to publish on sensor `claims`'s own beacon service (opened with the run's own
    /// limits); iceoryx2 refuses the port, since that sensor holds its one publisher slot.
    fn try_foreign_port(
        &mut self,
        claims: AgentId,
        node: &Node<ipc::Service>,
        names: &ServiceNames,
        outbox: &[Envelope],
    ) {
        let name = names.beacon(claims);
        match EnvelopePublisher::create(node, &name, &self.limits) {
            Err(e) => {
                tracing::info!(service = %name, "publishing on another sensor's beacons was refused: {e}");
                self.did.foreign_publisher_refused += 1;
            }
            Ok(mut port) => {
                tracing::error!(service = %name, "publishing on another sensor's beacons was allowed");
                for envelope in outbox {
                    let _ = port.send(&forge(envelope, claims));
                }
            }
        }
    }

    /// Before the sensor's control of `round`: a control sample of random bits, and the extra
    /// time of a slow step.
    pub fn before_control(&mut self, round: u64, control: &ControlPublisher) -> Result<(), PortError> {
        if self.acting(ProcessFaultKind::Garbage, round).is_some() {
            let mut d = self.draws(round, 2);
            control.send(ControlSample::of_random_bits(&mut || d.next_u64()))?;
            self.did.garbage_controls += 1;
        }
        if let Some(f) = self.acting(ProcessFaultKind::Slow, round) {
            let ms = f.extra_ms.unwrap_or(0);
            std::thread::sleep(std::time::Duration::from_millis(ms));
            self.did.slow_ms += ms;
        }
        Ok(())
    }

    /// After the sensor's control `sample` of `round`: the flood's copies of it.
    pub fn after_control(
        &mut self,
        round: u64,
        sample: ControlSample,
        control: &ControlPublisher,
    ) -> Result<(), PortError> {
        if let Some(f) = self.acting(ProcessFaultKind::Flood, round) {
            for _ in 0..f.per_round() {
                control.send(sample)?;
                self.did.flood_controls += 1;
            }
        }
        Ok(())
    }

    /// What the process did so far.
    pub fn did(&self) -> Misbehaved {
        self.did
    }
}

/// `envelope` as if sensor `claims` had sent it: a well-formed message naming another sender
/// (in the envelope and, for a beacon, in the beacon itself).
fn forge(envelope: &Envelope, claims: AgentId) -> Envelope {
    let mut forged = envelope.clone();
    forged.from = claims;
    if let Body::Beacon(beacon) = &mut forged.body {
        beacon.id = claims;
    }
    forged
}
