//! What every stream gets besides the samples, and the skeleton stage.
//!
//! * [`Announcer`]: the datagram streams (`--udp-out`, `--osc`), which have
//!   no connection to greet, get `hello` when it is first known, whenever it
//!   changes (a connection, a recalibration) and again with every `status`
//!   (about once a second, also while the glove is away), so that a client
//!   started late learns the calibration, the device id and the handedness
//!   within about a second. The WebSocket and the recording get theirs as
//!   before (on connect, in the sidecar).
//! * [`SkeletonStage`] (`--skeleton openxr`): every sample's OpenXR joint
//!   poses ([`exoglove_skeleton`]), computed once and handed to every
//!   publisher with [`Publisher::publish_skeleton`].

use crate::state::LiveState;
use exoglove_core::{Angle, JointName};
use exoglove_force::HandLayout;
use exoglove_glove::Hand;
use exoglove_publish::message::{hello_json, status_json};
use exoglove_publish::skeleton::with_skeleton_json;
use exoglove_publish::{HelloMsg, PublishError, Publisher, SampleMsg, SkeletonMsg, StatusMsg};
use exoglove_skeleton::{RestPose, SkeletonError, SkeletonModel};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// A `hello` is repeated on the datagram streams at least this often while
/// samples flow (status ticks repeat it too).
pub const HELLO_INTERVAL: Duration = Duration::from_secs(1);

struct Streams {
    publishers: Vec<Box<dyn Publisher>>,
    hello: Option<(HelloMsg, String)>,
    last_hello: Option<Instant>,
    errors: u64,
}

impl Streams {
    fn send_hello(&mut self) {
        if let Some((hello, json)) = &self.hello {
            for p in &mut self.publishers {
                if p.hello(hello, json).is_err() {
                    self.errors += 1;
                }
            }
            self.last_hello = Some(Instant::now());
        }
    }

    fn hello_due(&self) -> bool {
        self.last_hello
            .is_none_or(|t| t.elapsed() >= HELLO_INTERVAL)
    }
}

/// The datagram streams with their `hello` and `status`. Clone it freely:
/// the pipeline's publisher ([`Announcer::publisher`]), the observer that
/// gets the status ticks and the `hello` sink of the live state share one.
#[derive(Clone)]
pub struct Announcer {
    inner: Arc<Mutex<Streams>>,
}

impl Announcer {
    /// An announcer over `publishers` (UDP JSON, OSC).
    pub fn new(publishers: Vec<Box<dyn Publisher>>) -> Announcer {
        Announcer {
            inner: Arc::new(Mutex::new(Streams {
                publishers,
                hello: None,
                last_hello: None,
                errors: 0,
            })),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Streams> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A new `hello` (the start, a connection, a recalibration): sent now.
    pub fn hello(&self, hello: HelloMsg) {
        let json = hello_json(&hello);
        let mut s = self.lock();
        s.hello = Some((hello, json));
        s.send_hello();
    }

    /// A status tick (about once a second): `status` to every stream, and
    /// the `hello` again.
    pub fn status(&self, status: &StatusMsg) {
        let json = status_json(status);
        let mut s = self.lock();
        let mut errors = 0;
        for p in &mut s.publishers {
            if p.status(status, &json).is_err() {
                errors += 1;
            }
        }
        s.errors += errors;
        s.send_hello();
    }

    /// Failed sends of `hello` and `status` so far (counted, not fatal).
    pub fn errors(&self) -> u64 {
        self.lock().errors
    }

    /// The publisher that carries the samples to the same streams (and
    /// repeats the `hello` if no status tick did for [`HELLO_INTERVAL`]).
    pub fn publisher(&self) -> AnnouncedPublisher {
        AnnouncedPublisher {
            announcer: self.clone(),
        }
    }
}

/// See [`Announcer::publisher`].
pub struct AnnouncedPublisher {
    announcer: Announcer,
}

impl AnnouncedPublisher {
    fn each(
        &mut self,
        mut f: impl FnMut(&mut dyn Publisher) -> Result<(), PublishError>,
    ) -> Result<(), PublishError> {
        let mut s = self.announcer.lock();
        if s.hello_due() {
            s.send_hello();
        }
        let mut first_err = None;
        for p in &mut s.publishers {
            if let Err(e) = f(p.as_mut()) {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }
}

impl Publisher for AnnouncedPublisher {
    fn name(&self) -> &str {
        "datagrams"
    }

    fn publish(&mut self, sample: &SampleMsg, json: &str) -> Result<(), PublishError> {
        self.each(|p| p.publish(sample, json))
    }

    fn publish_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
        json: &str,
    ) -> Result<(), PublishError> {
        self.each(|p| p.publish_skeleton(sample, skeleton, json))
    }

    fn flush(&mut self) -> Result<(), PublishError> {
        let mut s = self.announcer.lock();
        let mut first_err = None;
        for p in &mut s.publishers {
            if let Err(e) = p.flush() {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }
}

/// How often the skeleton stage rereads the calibrated phalanx lengths.
const PHALANX_REFRESH: Duration = Duration::from_millis(500);

/// `--skeleton openxr`: computes every sample's OpenXR skeleton and hands
/// it, with the sample, to every publisher behind it.
pub struct SkeletonStage {
    inner: Vec<Box<dyn Publisher>>,
    state: Arc<LiveState>,
    layout: HandLayout,
    rest: RestPose,
    handedness: Hand,
    model: SkeletonModel,
    refreshed: Instant,
    angles: BTreeMap<JointName, Angle>,
}

impl SkeletonStage {
    /// The stage in front of `inner`, for the glove of `state` (its
    /// handedness, its calibrated phalanx lengths, reread about twice a
    /// second so that a recalibration shows), with the default hand layout
    /// and rest rule.
    pub fn new(
        inner: Vec<Box<dyn Publisher>>,
        state: Arc<LiveState>,
    ) -> Result<SkeletonStage, SkeletonError> {
        let layout = HandLayout::default();
        let rest = RestPose::default();
        let model = SkeletonModel::new(&layout, &state.phalanges(), &rest)?;
        Ok(SkeletonStage {
            inner,
            handedness: state.desc().handedness,
            state,
            layout,
            rest,
            model,
            refreshed: Instant::now(),
            angles: BTreeMap::new(),
        })
    }

    /// The skeleton of `sample`: the valid readings of joints named
    /// `finger.joint`; others follow the rest rule.
    pub fn skeleton(&mut self, sample: &SampleMsg) -> Result<SkeletonMsg, PublishError> {
        if self.refreshed.elapsed() >= PHALANX_REFRESH {
            self.refreshed = Instant::now();
            // A calibration whose lengths make no skeleton keeps the last one.
            if let Ok(m) = SkeletonModel::new(&self.layout, &self.state.phalanges(), &self.rest) {
                self.model = m;
            }
        }
        self.angles.clear();
        for (name, v) in &sample.joints {
            if let Some(j) = JointName::parse(name)
                && v.ok
                && v.theta_rad.is_finite()
            {
                self.angles.insert(j, Angle::from_rad(v.theta_rad));
            }
        }
        let pose = self
            .model
            .pose(self.handedness, &self.angles)
            .map_err(|e| PublishError::Other {
                publisher: "skeleton".into(),
                message: e.to_string(),
            })?;
        Ok(SkeletonMsg::from_pose(&pose))
    }
}

impl Publisher for SkeletonStage {
    fn name(&self) -> &str {
        "skeleton"
    }

    fn publish(&mut self, sample: &SampleMsg, json: &str) -> Result<(), PublishError> {
        let skeleton = self.skeleton(sample)?;
        let json = with_skeleton_json(json, &skeleton);
        let mut first_err = None;
        for p in &mut self.inner {
            if let Err(e) = p.publish_skeleton(sample, &skeleton, &json) {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }

    fn flush(&mut self) -> Result<(), PublishError> {
        let mut first_err = None;
        for p in &mut self.inner {
            if let Err(e) = p.flush() {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }

    fn hello(&mut self, hello: &HelloMsg, json: &str) -> Result<(), PublishError> {
        for p in &mut self.inner {
            p.hello(hello, json)?;
        }
        Ok(())
    }

    fn status(&mut self, status: &StatusMsg, json: &str) -> Result<(), PublishError> {
        for p in &mut self.inner {
            p.status(status, json)?;
        }
        Ok(())
    }
}

/// Two hands in one run: every sample's joint names prefixed by the hand
/// (`left.index.pip`), so that both hands' streams can share a target.
pub struct PrefixStage {
    prefix: String,
    inner: Vec<Box<dyn Publisher>>,
}

impl PrefixStage {
    /// Joint names `PREFIX.finger.joint` for the publishers `inner`.
    pub fn new(prefix: impl Into<String>, inner: Vec<Box<dyn Publisher>>) -> PrefixStage {
        PrefixStage {
            prefix: prefix.into(),
            inner,
        }
    }

    fn renamed(&self, sample: &SampleMsg) -> SampleMsg {
        let mut s = sample.clone();
        s.joints = sample
            .joints
            .iter()
            .map(|(k, v)| (format!("{}.{k}", self.prefix), *v))
            .collect();
        s
    }
}

impl Publisher for PrefixStage {
    fn name(&self) -> &str {
        "hand-prefix"
    }

    fn publish(&mut self, sample: &SampleMsg, _json: &str) -> Result<(), PublishError> {
        let s = self.renamed(sample);
        let json = exoglove_publish::message::sample_json(&s);
        let mut first_err = None;
        for p in &mut self.inner {
            if let Err(e) = p.publish(&s, &json) {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }

    fn publish_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
        _json: &str,
    ) -> Result<(), PublishError> {
        let s = self.renamed(sample);
        let json = with_skeleton_json(&exoglove_publish::message::sample_json(&s), skeleton);
        let mut first_err = None;
        for p in &mut self.inner {
            if let Err(e) = p.publish_skeleton(&s, skeleton, &json) {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }

    fn flush(&mut self) -> Result<(), PublishError> {
        let mut first_err = None;
        for p in &mut self.inner {
            if let Err(e) = p.flush() {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }
}
