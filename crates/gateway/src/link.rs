//! One gateway's zenoh session in a run: frames to each other host, and what comes in (frames
//! for this host, other gateways joining and leaving) in one queue the gateway's loop reads.

use crate::crossings::Crossings;
use crate::frame::Frame;
use crate::plan::{HostIndex, Plan};
use crate::session::Keys;
use crate::OverZenoh;
use std::sync::mpsc;
use std::time::Duration;
use zenoh::sample::SampleKind;
use zenoh::Wait;

/// What came in.
#[derive(Debug)]
pub enum Input {
    /// A frame for this host.
    Frame(Frame),
    /// Bytes for this host that are no frame.
    Garbage(String),
    /// Host `k`'s gateway joined the run (its liveliness token appeared).
    Joined(HostIndex),
    /// Host `k`'s gateway left (its token went: it ended, or its session was lost).
    Left(HostIndex),
}

/// Why the link failed.
#[derive(Debug, thiserror::Error)]
#[error("zenoh: {what}: {source}")]
pub struct LinkError {
    what: String,
    #[source]
    source: zenoh::Error,
}

impl LinkError {
    /// zenoh failed at `what`.
    pub fn new(what: impl Into<String>, source: zenoh::Error) -> Self {
        Self { what: what.into(), source }
    }
}

fn failed(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> LinkError {
    let what = what.into();
    move |source| LinkError { what, source }
}

/// The session of host `me` in the run of `plan`.
pub struct Link {
    me: HostIndex,
    session: zenoh::Session,
    publishers: Vec<Option<zenoh::pubsub::Publisher<'static>>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _liveliness: zenoh::liveliness::LivelinessToken,
    _gateways: zenoh::pubsub::Subscriber<()>,
    inputs: mpsc::Receiver<Input>,
    /// What this host sent across.
    pub crossings: Crossings,
}

impl Link {
    /// Joins the run of `plan` as host `me` over `session`: listens on its own key, tells the
    /// others it is there, and follows the other gateways' presence.
    pub fn join(session: zenoh::Session, plan: &Plan, me: HostIndex) -> Result<Self, LinkError> {
        let keys = Keys::new(&plan.run);
        let (sender, inputs) = mpsc::channel();
        let frames = sender.clone();
        let subscriber = session
            .declare_subscriber(keys.to_host(plan.name(me).as_str()))
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                let input = match Frame::decode(&bytes) {
                    Ok(frame) => Input::Frame(frame),
                    Err(e) => Input::Garbage(e.to_string()),
                };
                let _ = frames.send(input);
            })
            .wait()
            .map_err(failed("subscribing to this host's frames"))?;
        let names: Vec<String> = plan.hosts.iter().map(|h| h.to_string()).collect();
        let prefix = keys.gateway("");
        let gateways = session
            .liveliness()
            .declare_subscriber(keys.gateways())
            .history(true)
            .callback(move |sample| {
                let name = sample.key_expr().as_str().strip_prefix(prefix.as_str()).unwrap_or_default();
                let Some(k) = names.iter().position(|n| n == name) else { return };
                let input = match sample.kind() {
                    SampleKind::Put => Input::Joined(k as HostIndex),
                    SampleKind::Delete => Input::Left(k as HostIndex),
                };
                let _ = sender.send(input);
            })
            .wait()
            .map_err(failed("following the other gateways"))?;
        let token = session
            .liveliness()
            .declare_token(keys.gateway(plan.name(me).as_str()))
            .wait()
            .map_err(failed("telling the others this gateway is there"))?;
        let mut publishers = Vec::with_capacity(plan.hosts.len());
        for (k, host) in plan.hosts.iter().enumerate() {
            if k == me as usize {
                publishers.push(None);
                continue;
            }
            let publisher = session
                .declare_publisher(keys.to_host(host.as_str()))
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .priority(zenoh::qos::Priority::RealTime)
                .express(true)
                .wait()
                .map_err(failed(format!("a publisher to host {host}")))?;
            publishers.push(Some(publisher));
        }
        Ok(Self {
            me,
            session,
            publishers,
            _subscriber: subscriber,
            _liveliness: token,
            _gateways: gateways,
            inputs,
            crossings: Crossings::default(),
        })
    }

    /// Sends `frame` to host `to`; returns its bytes.
    pub fn send(&mut self, to: HostIndex, frame: &Frame) -> Result<usize, LinkError> {
        let bytes = frame.encode();
        let len = bytes.len();
        if let Some(Some(publisher)) = self.publishers.get(to as usize) {
            publisher.put(bytes).wait().map_err(failed(format!("sending to host {to}")))?;
            self.crossings.frame(self.me, to, len);
        }
        Ok(len)
    }

    /// The next input, waiting at most `timeout` (`None` if nothing came).
    pub fn next(&self, timeout: Duration) -> Option<Input> {
        match timeout.is_zero() {
            true => self.inputs.try_recv().ok(),
            false => self.inputs.recv_timeout(timeout).ok(),
        }
    }

    /// The session (to close it).
    pub fn close(self) {
        let _ = self.session.close().wait();
    }
}
