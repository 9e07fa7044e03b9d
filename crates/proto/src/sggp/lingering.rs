//! After a session: a sensor keeps telling that it is done for a while (lingering), so that
//! neighbours still in it end it too, and tells the admission of the won attempt to admitted
//! neighbours still in the donor (their father crashed during the growth, and the seed's `Done`
//! outran the admission to their subtree). A merge goes on with its next part once the
//! sensor has handed over. A sensor the session left alone, with no neighbour of its group
//! but some of the other group, goes over to that one when it stops lingering (it rejoins a
//! group it can reach), and so does a small pocket of the donor cut off from the rest of it
//! ([`Pocket`]).

use crate::envelope::Destination;
use crate::sggp::digest::SessionId;
use crate::sggp::growing::{admitted_in_donor, touches};
use crate::sggp::machine::{Finished, SggpInput};
use crate::sggp::messages::{Grow, ProtocolMessage};
use crate::sggp::plan::SessionPlan;
use crate::sggp::pocket::{may_go_over, Pocket};
use crate::sggp::timers::Timer;
use crate::sggp::Sggp;
use crate::AgentId;

impl Sggp {
    /// `attempt` of session `id` (planned as `plan`) is done: the sensor lingers, and a merge
    /// goes on with its next part or the remainder's switch. `admission`: the `Grow` it passed
    /// on, if it grew; `ends`: the seed and the anchor it knew.
    pub(super) fn finish(
        &mut self,
        id: SessionId,
        attempt: u16,
        plan: SessionPlan,
        admission: Option<Grow>,
        ends: [Option<AgentId>; 2],
        input: &SggpInput<'_>,
    ) {
        let admission = admission.filter(|g| !g.admitted.is_empty());
        let mut finished = Finished {
            id,
            attempt,
            admission,
            next: None,
            ends,
            alone_at_end: false,
            keep: plan.keep,
            pocket: None,
            in_pocket: true,
        };
        finished.alone_at_end = self.stranded(&finished, input, true);
        self.finished = Some(finished);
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

    /// A message heard outside a session: a donor sensor still in the donor keeps a `Grow` of
    /// the finished session's won attempt that admits it, and joins by it ([`Sggp::join_late`]).
    pub(super) fn hear_late(&mut self, message: &ProtocolMessage) {
        let Some(finished) = &mut self.finished else { return };
        let ProtocolMessage::Grow(grow) = message else { return };
        let ours = grow.session == finished.id && grow.attempt == finished.attempt;
        if ours && self.group == finished.id.donor && grow.admitted.binary_search(&self.me).is_ok() {
            finished.admission = Some(grow.clone());
            self.timers.disarm(Timer::Admission);
        }
    }

    /// Outside a session, a donor sensor that the finished session's admission admits joins
    /// the receiver once it touches it ([`touches`]), as in the growth: it learnt of its
    /// admission late, or its session ended before it touched the receiver.
    pub(super) fn join_late(&mut self, input: &SggpInput<'_>) {
        let Some(finished) = &self.finished else { return };
        let Some(grow) = &finished.admission else { return };
        let id = finished.id;
        let admitted = self.group == id.donor && grow.admitted.binary_search(&self.me).is_ok();
        if admitted && touches(input, id.receiver) {
            self.join(id);
        }
    }

    /// While lingering, a sensor that grew tells admitted neighbours still in the donor, every
    /// `retry_rounds`; once it stops lingering it forgets the admission. A donor sensor of a
    /// split gathers its pocket from its near donor neighbours' digests of the session.
    pub(super) fn linger(&mut self, input: &SggpInput<'_>) {
        let Some(finished) = &mut self.finished else { return };
        let id = finished.id;
        let lingering = self.timers.is_armed(Timer::Linger);
        let pocket = (lingering && self.group == id.donor && !id.is_merge()).then(|| {
            let near = || input.peers.iter().filter(|p| p.near);
            let touching = near().any(|p| p.group == id.receiver);
            let heard = near()
                .filter(|p| p.group == id.donor)
                .filter_map(|p| p.digest.filter(|d| d.session == id).and_then(|d| d.pocket));
            Pocket::around(self.me, touching, heard)
        });
        finished.in_pocket &= pocket.is_some_and(|p| cut_off(&p, finished));
        finished.pocket = pocket;
        if !lingering {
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

    /// Whether this donor sensor of a split is left alone, so that it goes over to the
    /// receiver: it has no near neighbour of its own group and (`reaching`) some of the
    /// receiver, and it is not the anchor (which stands for the donor). A donor that a merge
    /// dissolves goes by the merge's rules. A sensor of the receiver never goes back: it joined touching the
    /// receiver ([`Sggp::admit`]), so only motion since can have left it alone, and that is
    /// the control law's (moving back, it swapped groups with a donor sensor going over to
    /// it: schedule 8283 of the fault study).
    fn stranded(&self, finished: &Finished, input: &SggpInput<'_>, reaching: bool) -> bool {
        let id = finished.id;
        let near = || input.peers.iter().filter(|p| p.near);
        let alone = near().all(|p| p.group != self.group) && (!reaching || near().any(|p| p.group == id.receiver));
        self.group == id.donor && !id.is_merge() && alone && !finished.ends.contains(&Some(self.me))
    }

    /// When it stops lingering, a donor sensor that its split left alone (at its end among
    /// neighbours of the receiver, and still without one of its own now) goes over to the
    /// receiver: its neighbours were admitted and it was not, and a sensor alone tracks its
    /// target with nobody.
    /// Not earlier: every neighbour still in the session keeps the sensor lingering, so the
    /// session is over around it (elsewhere it may still run: the runtime's checker counts a
    /// sensor that went over alone against no share). A sensor that motion left alone only
    /// later does not move: that is the control law's. So does a sensor whose pocket
    /// ([`cut_off`]) has been cut off from the donor in every round it lingered: the growth
    /// left it so, and its members stop lingering a few rounds apart, those left behind being
    /// a smaller pocket that touches the ones that went.
    pub(super) fn rejoin(&mut self, input: &SggpInput<'_>) {
        let Some(finished) = &self.finished else { return };
        let alone = finished.alone_at_end && self.stranded(finished, input, false);
        let pocketed = finished.in_pocket && finished.pocket.is_some();
        // Never to a group whose target is gone (its merge may be over already).
        let tracked = input.targets.iter().any(|t| t.id == finished.id.receiver);
        if (alone || pocketed) && tracked {
            self.join(finished.id);
        }
    }
}

/// Whether `pocket` is cut off from the donor as a pocket that goes over to the receiver
/// ([`Sggp::rejoin`]): its sensor's whole component of the donor, touching the receiver,
/// without the seed or the anchor the sensor knew (the anchor stands for the donor), and less
/// than half of what the donor keeps (so it is not the donor's main part, which a crash of the
/// anchor would otherwise send over).
fn cut_off(pocket: &Pocket, finished: &Finished) -> bool {
    let ends = || finished.ends.iter().flatten();
    pocket.is_closed()
        && may_go_over(pocket.len(), finished.keep)
        && pocket.touches()
        && !ends().any(|e| pocket.ids().contains(e))
}
