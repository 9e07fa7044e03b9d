//! After a session: a sensor keeps telling that it is done for a while (lingering), so that
//! neighbours still in it end it too, and tells the admission of the won attempt to admitted
//! neighbours still in the donor (their father crashed during the growth, and the seed's `Done`
//! outran the admission to their subtree). A merge goes on with its next part once the
//! sensor has handed over.

use crate::envelope::Destination;
use crate::sggp::digest::SessionId;
use crate::sggp::growing::admitted_in_donor;
use crate::sggp::machine::{Finished, SggpInput};
use crate::sggp::messages::{Grow, ProtocolMessage};
use crate::sggp::plan::SessionPlan;
use crate::sggp::timers::Timer;
use crate::sggp::Sggp;

impl Sggp {
    /// `attempt` of session `id` (planned as `plan`) is done: the sensor lingers, and a merge
    /// goes on with its next part or the remainder's switch. `admission`: the `Grow` it passed
    /// on, if it grew.
    pub(super) fn finish(
        &mut self,
        id: SessionId,
        attempt: u16,
        plan: SessionPlan,
        admission: Option<Grow>,
        input: &SggpInput<'_>,
    ) {
        let admission = admission.filter(|g| !g.admitted.is_empty());
        self.finished = Some(Finished { id, attempt, admission, next: None });
        self.timers.disarm_all(&Timer::OF_SESSION);
        self.timers.disarm(Timer::Admission);
        self.timers.arm(Timer::Linger, input.round);
        if self.group != id.donor {
            return;
        }
        if let Some(next) = plan.next {
            if let Some(finished) = &mut self.finished {
                finished.next = Some(next);
            }
        } else if let Some(remainder) = plan.remainder {
            self.group = remainder;
        }
    }

    /// A message heard outside a session: a donor sensor still in the donor joins if a `Grow`
    /// of the finished session's won attempt admits it.
    pub(super) fn hear_late(&mut self, message: &ProtocolMessage) {
        let Some(finished) = &mut self.finished else { return };
        let ProtocolMessage::Grow(grow) = message else { return };
        let ours = grow.session == finished.id && grow.attempt == finished.attempt;
        if ours && self.group == finished.id.donor && grow.admitted.binary_search(&self.me).is_ok() {
            finished.admission = Some(grow.clone());
            let id = finished.id;
            self.join(id);
            self.timers.disarm(Timer::Admission);
        }
    }

    /// While lingering, a sensor that grew tells admitted neighbours still in the donor, every
    /// `retry_rounds`; once it stops lingering it forgets the admission.
    pub(super) fn linger(&mut self, input: &SggpInput<'_>) {
        let Some(finished) = &mut self.finished else { return };
        if !self.timers.is_armed(Timer::Linger) {
            finished.admission = None;
            return;
        }
        let Some(grow) = &finished.admission else { return };
        let waiting = input.peers.iter().any(|p| admitted_in_donor(p, grow));
        let due = self.timers.since(Timer::Admission, input.round).is_none_or(|s| s >= self.config.retry_rounds);
        if waiting && due {
            let message = Grow { round: input.round, sons: Vec::new(), ..grow.clone() };
            self.timers.arm(Timer::Admission, input.round);
            self.send(Destination::Broadcast, ProtocolMessage::Grow(message));
        }
    }
}
