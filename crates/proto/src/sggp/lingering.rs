//! After a session: a sensor keeps telling that it is done for a while (lingering), so that
//! neighbours still in it end it too, and tells the admission of the won attempt to admitted
//! neighbours still in the donor (their father crashed during the growth, and the seed's `Done`
//! outran the admission to their subtree). A merge goes on with its next part once the
//! sensor has handed over. A sensor the session left alone, with no neighbour of its group
//! but some of the other group, goes over to that one when it stops lingering (it rejoins a
//! group it can reach), and so does a small pocket of the donor cut off from the rest of it
//! ([`Pocket`]); a receiver sensor goes back only beside the donor's main part.

use crate::envelope::Destination;
use crate::sggp::growing::{admitted_in_donor, touches};
use crate::sggp::machine::{Finished, SggpInput};
use crate::sggp::messages::{Grow, ProtocolMessage};
use crate::sggp::pocket::{may_go_over, Pocket};
use crate::sggp::progress::key_of;
use crate::sggp::session::Session;
use crate::sggp::timers::Timer;
use crate::sggp::Sggp;
use crate::{AgentId, TargetId};

impl Sggp {
    /// The attempt of `session` is done: the sensor lingers, and a merge goes on with its next
    /// part or the remainder's switch. `admission`: the `Grow` it passed on, if it grew;
    /// `ran_out`: its election ran out; `ends`: the seed and the anchor it knew. A sensor that
    /// only passed the session on lingers too (a neighbour of the session may hear of its end
    /// only from it) and does nothing else: it had no part in it.
    pub(super) fn finish(
        &mut self,
        session: &Session,
        admission: Option<Grow>,
        ran_out: bool,
        ends: [Option<AgentId>; 2],
        input: &SggpInput<'_>,
    ) {
        let (id, attempt, plan) = (session.id, session.attempt, session.plan);
        let admission = admission.filter(|g| !g.admitted.is_empty());
        // A donor sensor that finishes a session tells the others how far its group has come,
        // also one that the session took into the receiver: a merge's part may take all the
        // donor has left, and then no sensor of the donor is left to tell it.
        if (self.group == id.donor || session.joined) && !session.passing() {
            self.learn_progress(id.donor, key_of(&id), input.round);
        }
        let mut finished = Finished {
            id,
            attempt,
            admission,
            ran_out,
            next: None,
            ends,
            alone_at_end: false,
            beside_donor: false,
            keep: plan.keep,
            pocket: None,
            in_pocket: if session.passing() { Some(false) } else { None },
            left: false,
        };
        finished.alone_at_end = !session.passing() && self.stranded(&finished, input, true);
        self.finished = Some(finished);
        self.timers.disarm_all(&Timer::OF_SESSION);
        self.timers.disarm(Timer::Admission);
        self.timers.arm(Timer::Linger, input.round);
        if self.group != id.donor || session.passing() {
            return;
        }
        if let Some(next) = plan.next {
            if let Some(finished) = &mut self.finished {
                finished.next = Some(next);
            }
        } else if let Some(remainder) = plan.remainder {
            self.came_into(remainder, id.change_key());
        }
    }

    /// A message heard outside a session: a donor sensor still in the donor keeps a `Grow` of
    /// the finished session's won attempt that admits it, and joins by it ([`Sggp::join_late`]);
    /// not one that joined and has left the receiver since ([`Finished::left`]): it would go
    /// back and forth between the two groups while its neighbours linger.
    pub(super) fn hear_late(&mut self, message: &ProtocolMessage) {
        let Some(finished) = &mut self.finished else { return };
        let ProtocolMessage::Grow(grow) = message else { return };
        let ours = grow.session == finished.id && grow.attempt == finished.attempt && !finished.left;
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
            let of_donor = || near().filter(|p| p.group == id.donor);
            // A donor neighbour in no session, or in another: one that came into the donor
            // later, or the donor's main part gone on to its next change. It links the pocket
            // to more of the donor than the session's sensors tell (104 sensors: three went
            // over from a pocket that newcomers linked to the rest, 23/29 against 26/26).
            let open = of_donor().any(|p| p.digest.is_none_or(|d| d.session != id));
            let heard = of_donor().filter_map(|p| p.digest.filter(|d| d.session == id).and_then(|d| d.pocket));
            // A donor neighbour still in the session tells no pocket yet: this one is not
            // whole, and the round is not judged.
            let whole = of_donor().all(|p| p.digest.is_none_or(|d| d.session != id || d.pocket.is_some()));
            (Pocket::around(self.me, touching, open, heard), whole)
        });
        finished.in_pocket = match pocket {
            Some((p, true)) => Some(finished.in_pocket.unwrap_or(true) && cut_off(&p, finished)),
            Some((_, false)) => finished.in_pocket,
            None => Some(false),
        };
        finished.pocket = pocket.map(|(p, _)| p);
        if lingering && self.group == id.receiver && !id.is_merge() {
            if let Some(beside) = beside_the_donor(finished, input) {
                finished.beside_donor = beside;
            }
        }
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

    /// Whether this sensor of a split is left alone, so that it goes to the session's other
    /// group: it has no near neighbour of its own group and (`reaching`) some of the other,
    /// and it is neither the seed nor the anchor it knew (each stands for the group it starts).
    /// A donor that a merge dissolves goes by the merge's rules.
    fn stranded(&self, finished: &Finished, input: &SggpInput<'_>, reaching: bool) -> bool {
        let id = finished.id;
        let other = match self.group {
            g if g == id.donor => id.receiver,
            g if g == id.receiver => id.donor,
            _ => return false,
        };
        let near = || input.peers.iter().filter(|p| p.near);
        let alone = near().all(|p| p.group != self.group) && (!reaching || near().any(|p| p.group == other));
        !id.is_merge() && alone && !finished.ends.contains(&Some(self.me))
    }

    /// When it stops lingering, a sensor that its split left alone (at its end among
    /// neighbours of the other group, and still without one of its own now) goes to that
    /// group. A donor sensor goes over to the receiver: its neighbours were admitted and it
    /// was not, and a sensor alone tracks its target with nobody. A receiver sensor goes back
    /// to the donor: it joined touching the receiver, and motion during the growth drew it
    /// off (schedule 5765 of the fault study: joined at 8.81 for a range of 9, 9.01 by the
    /// growth's end); it goes back only beside a donor sensor in the donor's main part
    /// ([`Finished::beside_donor`]), never beside one left alone, with which it would swap
    /// groups (schedule 8283).
    /// Not earlier: every neighbour still in the session keeps the sensor lingering, so the
    /// session is over around it (elsewhere it may still run: the runtime's checker counts a
    /// sensor that moved alone against no share). A sensor that motion left alone only
    /// later does not move: that is the control law's. A donor sensor whose pocket
    /// ([`cut_off`]) has been cut off from the donor in every round it lingered goes over too:
    /// the growth left it so, and its members stop lingering a few rounds apart, those left
    /// behind being a smaller pocket that touches the ones that went.
    pub(super) fn rejoin(&mut self, input: &SggpInput<'_>) {
        let Some(finished) = &self.finished else { return };
        let id = finished.id;
        let alone = finished.alone_at_end && self.stranded(finished, input, false);
        // Never to a group whose target is gone (its merge may be over already).
        let tracked = |group: TargetId| input.targets.iter().any(|t| t.id == group);
        if self.group == id.donor {
            let pocketed = finished.in_pocket == Some(true) && finished.pocket.is_some();
            if (alone || pocketed) && tracked(id.receiver) {
                self.join(id);
            }
        } else if self.group == id.receiver && alone && finished.beside_donor && tracked(id.donor) {
            self.came_into(id.donor, id.change_key());
        }
    }
}

/// Whether a receiver sensor of a split has a near donor neighbour in the donor's main part,
/// by the pockets its near donor neighbours tell in their digests of the session: one whose
/// pocket is not [`cut_off`] (`None`: none of them tells one this round).
fn beside_the_donor(finished: &Finished, input: &SggpInput<'_>) -> Option<bool> {
    let id = finished.id;
    let mut told = input
        .peers
        .iter()
        .filter(|p| p.near && p.group == id.donor)
        .filter_map(|p| p.digest.filter(|d| d.session == id).and_then(|d| d.pocket))
        .peekable();
    told.peek()?;
    Some(told.any(|p| !cut_off(&p, finished)))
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
