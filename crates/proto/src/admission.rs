//! What a sensor process admits from its neighbours' beacon ports, and what it rejects.
//!
//! Each sensor publishes on a beacon service of its own, of which it holds the one publisher
//! slot, so the port a message came by names its sender for certain. An honest sender puts at
//! most one beacon and [`MAX_PER_ROUND`] protocol messages on its port in a round
//! ([`within_budget`]), and, in lock-step, never a message of a round the receiver has not
//! reached. [`Admission`] holds every received message to those facts, before anything else
//! sees it, and counts what it rejects by sender and [`Reason`]: a faulty or hostile process
//! can then cost its neighbours only a bounded amount of work and memory per round (the
//! iceoryx2 buffer of its port bounds what they read; the budget bounds what they keep).

use crate::sggp::messages::MAX_PER_ROUND;
use crate::{AgentId, Body, Envelope, MessageKind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Rounds ahead of the receiver a message may claim to be from in lock-step: a neighbour can be
/// in the receiver's round already, never later (the world publishes a round only when every
/// control of the one before is in).
pub const LOCKSTEP_LEAD: u64 = 0;

/// The same in real time: the world moves on every dt, so a neighbour may have seen newer
/// observations than the receiver, by as much as the receiver was held up (50 rounds are
/// 100 ms at the default dt).
pub const REALTIME_LEAD: u64 = 50;

/// Most admitted messages of one sender a receiver holds for later rounds (those of its own
/// round and the rounds ahead) when messages may be `lead` rounds ahead: the budget of
/// `lead + 1` rounds.
pub const fn held_per_sender(lead: u64) -> usize {
    (lead as usize + 1) * (1 + MAX_PER_ROUND)
}

/// Rounds in a row in which a sender's port carries more rejected samples than an honest
/// round's whole budget before the receiver puts the sender in quarantine: it then ignores
/// everything of that port, as if the link were lost. A sender that floods its port drowns its
/// own honest messages in it (a port keeps only its newest samples), so its neighbours would
/// otherwise go on hearing copies of its beacons but never its protocol messages, and wait
/// for them (one such sensor kept Case 1 from splitting at all).
pub const STRIKES: u32 = 3;

/// Rounds in a row without a rule broken after which a sender leaves quarantine.
pub const PAROLE: u32 = 50;

/// Why a received sample was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reason {
    /// Its bytes are not a message ([`crate::codec`] refused them).
    Undecodable,
    /// It claims another sender than the owner of the port it came by (in the envelope, or in
    /// the beacon it carries).
    Forged,
    /// Its sender had already sent its round's beacon, or its round's protocol messages.
    Excess,
    /// It claims a round further ahead of the receiver's than the lead allowed
    /// ([`LOCKSTEP_LEAD`], [`REALTIME_LEAD`]).
    FromTheFuture,
    /// Its sender is in quarantine: it broke the rules for [`STRIKES`] rounds in a row.
    Quarantined,
}

/// Samples rejected, by [`Reason`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Rejected {
    /// Bytes that are no message.
    pub undecodable: u64,
    /// Messages claiming another sender.
    pub forged: u64,
    /// Messages beyond the sender's budget of the round.
    pub excess: u64,
    /// Messages claiming a round too far ahead.
    pub from_the_future: u64,
    /// Samples of a sender in quarantine, whatever they were.
    #[serde(default)]
    pub quarantined: u64,
}

impl Rejected {
    /// Counts one rejection for `reason`.
    pub fn count(&mut self, reason: Reason) {
        match reason {
            Reason::Undecodable => self.undecodable += 1,
            Reason::Forged => self.forged += 1,
            Reason::Excess => self.excess += 1,
            Reason::FromTheFuture => self.from_the_future += 1,
            Reason::Quarantined => self.quarantined += 1,
        }
    }

    /// Adds `other`'s counts.
    pub fn add(&mut self, other: &Rejected) {
        self.undecodable += other.undecodable;
        self.forged += other.forged;
        self.excess += other.excess;
        self.from_the_future += other.from_the_future;
        self.quarantined += other.quarantined;
    }

    /// Every rejection.
    pub fn total(&self) -> u64 {
        self.undecodable + self.forged + self.excess + self.from_the_future + self.quarantined
    }
}

/// Whether `sent`, what one sender sent in one round, keeps to an honest sender's budget: at
/// most one beacon and [`MAX_PER_ROUND`] protocol messages.
pub fn within_budget<'a>(sent: impl IntoIterator<Item = &'a Envelope>) -> bool {
    let (beacons, protocol) = sent.into_iter().fold((0, 0), |(b, p), e| match e.kind() {
        MessageKind::Beacon => (b + 1, p),
        _ => (b, p + 1),
    });
    beacons <= 1 && protocol <= MAX_PER_ROUND
}

/// What one sender's port has carried in one round so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct RoundSent {
    round: u64,
    beacons: usize,
    protocol: usize,
}

/// How a sender stands with one receiver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct Standing {
    /// Rules broken in the current round.
    broken: u64,
    /// Rounds in a row with more broken than an honest round's budget.
    strikes: u32,
    /// In quarantine: rounds in a row since with nothing broken.
    quarantine: Option<u32>,
}

/// The admission of one receiver: the budget used per sender in the rounds it may still
/// receive, how each sender stands, and the rejections per sender.
#[derive(Debug, Clone)]
pub struct Admission {
    lead: u64,
    sent: BTreeMap<AgentId, Vec<RoundSent>>,
    standing: BTreeMap<AgentId, Standing>,
    rejected: BTreeMap<AgentId, Rejected>,
    /// Every quarantine begun: the sender and the receiver's round.
    quarantines: Vec<(AgentId, u64)>,
}

impl Admission {
    /// Nothing received yet; messages may be `lead` rounds ahead of the receiver.
    pub fn new(lead: u64) -> Self {
        Self {
            lead,
            sent: BTreeMap::new(),
            standing: BTreeMap::new(),
            rejected: BTreeMap::new(),
            quarantines: Vec::new(),
        }
    }

    /// Admits or rejects `envelope`, which came by the port of `sender`, at the receiver's
    /// round `tick`; messages of rounds before `oldest` are no longer counted (the receiver
    /// drops them as stale, honest leftovers of a port it did not read). Everything of a
    /// sender in quarantine is rejected as such (and still judged, to see whether it keeps
    /// to the rules again).
    pub fn admit(&mut self, sender: AgentId, envelope: &Envelope, tick: u64, oldest: u64) -> Result<(), Reason> {
        let verdict = self.judge(sender, envelope, tick, oldest);
        let standing = self.standing.entry(sender).or_default();
        standing.broken += u64::from(verdict.is_err());
        let verdict = match standing.quarantine {
            Some(_) => Err(Reason::Quarantined),
            None => verdict,
        };
        if let Err(reason) = verdict {
            self.rejected.entry(sender).or_default().count(reason);
        }
        verdict
    }

    /// Ends the receiver's reading of `sender`'s port in round `tick`: a round with more rules
    /// broken than an honest round has messages is a strike, [`STRIKES`] in a row put the
    /// sender in quarantine, and [`PAROLE`] rounds in a row with none broken take it out.
    pub fn end_round(&mut self, sender: AgentId, tick: u64) {
        let Some(standing) = self.standing.get_mut(&sender) else { return };
        let broken = std::mem::take(&mut standing.broken);
        match standing.quarantine {
            Some(calm) if broken == 0 && calm + 1 >= PAROLE => *standing = Standing::default(),
            Some(calm) => standing.quarantine = Some(if broken == 0 { calm + 1 } else { 0 }),
            None if broken > (1 + MAX_PER_ROUND) as u64 => {
                standing.strikes += 1;
                if standing.strikes >= STRIKES {
                    standing.quarantine = Some(0);
                    self.quarantines.push((sender, tick));
                }
            }
            None => standing.strikes = 0,
        }
    }

    /// Every quarantine begun, in order: the sender and the receiver's round.
    pub fn quarantines(&self) -> &[(AgentId, u64)] {
        &self.quarantines
    }

    fn judge(&mut self, sender: AgentId, envelope: &Envelope, tick: u64, oldest: u64) -> Result<(), Reason> {
        let names_another = match &envelope.body {
            Body::Beacon(beacon) => beacon.id != sender,
            Body::Protocol(_) => false,
        };
        if envelope.from != sender || names_another {
            return Err(Reason::Forged);
        }
        let round = envelope.sent_round();
        if round > tick.saturating_add(self.lead) {
            return Err(Reason::FromTheFuture);
        }
        if round < oldest {
            // Stale: not counted against anything, and dropped by the caller.
            return Ok(());
        }
        let rounds = self.sent.entry(sender).or_default();
        rounds.retain(|r| r.round >= oldest);
        let used = match rounds.iter_mut().find(|r| r.round == round) {
            Some(used) => used,
            None => {
                rounds.push(RoundSent { round, beacons: 0, protocol: 0 });
                rounds.last_mut().expect("just pushed")
            }
        };
        let (count, most) = match envelope.kind() {
            MessageKind::Beacon => (&mut used.beacons, 1),
            _ => (&mut used.protocol, MAX_PER_ROUND),
        };
        if *count >= most {
            return Err(Reason::Excess);
        }
        *count += 1;
        Ok(())
    }

    /// Counts `samples` samples of `sender`'s port that did not decode (as rules broken).
    pub fn undecodable(&mut self, sender: AgentId, samples: u64) {
        if samples > 0 {
            self.rejected.entry(sender).or_default().undecodable += samples;
            self.standing.entry(sender).or_default().broken += samples;
        }
    }

    /// Forgets the budget of senders not in `keep` (their ports were closed); a quarantine
    /// stays.
    pub fn retain_senders(&mut self, keep: impl Fn(AgentId) -> bool) {
        self.sent.retain(|&id, _| keep(id));
    }

    /// What was rejected, by sender (only senders with a rejection).
    pub fn rejected(&self) -> &BTreeMap<AgentId, Rejected> {
        &self.rejected
    }

    /// Every rejection, over all senders.
    pub fn total(&self) -> Rejected {
        let mut all = Rejected::default();
        for r in self.rejected.values() {
            all.add(r);
        }
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::beacon::Beacon;
    use crate::envelope::Destination;
    use proptest::prelude::*;

    fn beacon(from: u32, round: u64) -> Envelope {
        Envelope {
            from: AgentId(from),
            to: Destination::Broadcast,
            body: Body::Beacon(Beacon::resting(AgentId(from), round)),
        }
    }

    /// What a port carries in random order: beacons of senders (some claiming another sender),
    /// several per round, of rounds before, at and after the receiver's.
    fn carried() -> impl Strategy<Value = Vec<(u32, u32, u64)>> {
        prop::collection::vec((0u32..3, 0u32..3, 0u64..8), 0..60)
    }

    proptest! {
        /// Whatever the ports carry, a receiver admits from each sender at most one beacon per
        /// round, nothing forged and nothing too far ahead, and counts every other message it
        /// did not drop as stale exactly once.
        #[test]
        fn admission_keeps_each_sender_to_its_budget(samples in carried(), tick in 2u64..6, lead in 0u64..3) {
            let oldest = tick - 1;
            let mut admission = Admission::new(lead);
            let mut admitted: BTreeMap<(u32, u64), usize> = BTreeMap::new();
            let mut judged = 0u64;
            for &(port, from, round) in &samples {
                let e = beacon(from, round);
                let verdict = admission.admit(AgentId(port), &e, tick, oldest);
                if verdict.is_ok() && round >= oldest {
                    prop_assert_eq!(from, port);
                    prop_assert!(round <= tick + lead);
                    *admitted.entry((port, round)).or_default() += 1;
                }
                if from != port || round >= oldest {
                    judged += 1;
                }
            }
            prop_assert!(admitted.values().all(|&k| k == 1));
            let kept: u64 = admitted.len() as u64;
            prop_assert_eq!(admission.total().total() + kept, judged);
        }
    }

    /// A sender that breaks the rules beyond an honest round's budget three rounds in a row is
    /// ignored from then on, and heard again after fifty calm rounds; one that breaks them less
    /// often is never put in quarantine.
    #[test]
    fn a_flooding_sender_is_put_in_quarantine_and_let_out_when_calm() {
        let mut admission = Admission::new(LOCKSTEP_LEAD);
        let flood = |a: &mut Admission, tick: u64, copies: usize| {
            let verdicts: Vec<_> =
                (0..copies).map(|_| a.admit(AgentId(1), &beacon(1, tick - 1), tick, tick - 1)).collect();
            a.end_round(AgentId(1), tick);
            verdicts
        };
        for tick in 1..=20 {
            assert_eq!(flood(&mut admission, tick, 5)[0], Ok(()), "4 excess copies a round are no strike");
        }
        for tick in 21..=23 {
            assert_eq!(flood(&mut admission, tick, 6)[0], Ok(()), "strike {}", tick - 20);
        }
        assert_eq!(admission.quarantines(), &[(AgentId(1), 23)]);
        assert_eq!(flood(&mut admission, 24, 1), vec![Err(Reason::Quarantined)], "even a lone beacon");
        for tick in 25..24 + PAROLE as u64 {
            assert_eq!(flood(&mut admission, tick, 1), vec![Err(Reason::Quarantined)]);
        }
        assert_eq!(flood(&mut admission, 24 + PAROLE as u64, 1), vec![Ok(())], "out after {PAROLE} calm rounds");
        assert_eq!(admission.rejected()[&AgentId(1)].quarantined, PAROLE as u64);
    }

    #[test]
    fn an_honest_round_is_within_budget_and_a_second_beacon_is_not() {
        let one = [beacon(1, 4)];
        assert!(within_budget(&one));
        assert!(!within_budget(&[beacon(1, 4), beacon(1, 4)]));
        let mut admission = Admission::new(LOCKSTEP_LEAD);
        assert_eq!(admission.admit(AgentId(1), &beacon(1, 4), 4, 3), Ok(()));
        assert_eq!(admission.admit(AgentId(1), &beacon(1, 4), 4, 3), Err(Reason::Excess));
        assert_eq!(admission.admit(AgentId(1), &beacon(2, 4), 4, 3), Err(Reason::Forged));
        assert_eq!(admission.admit(AgentId(1), &beacon(1, 5), 4, 3), Err(Reason::FromTheFuture));
        assert_eq!(Admission::new(REALTIME_LEAD).admit(AgentId(1), &beacon(1, 5), 4, 3), Ok(()));
        assert_eq!(admission.admit(AgentId(1), &beacon(1, 3), 4, 3), Ok(()));
        let from_1 = admission.rejected()[&AgentId(1)];
        assert_eq!((from_1.excess, from_1.forged, from_1.from_the_future, from_1.undecodable), (1, 1, 1, 0));
    }
}
