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
//! * [`PrefixStage`] (two gloves in one run): every message of the
//!   publishers behind it names its hand ([`exoglove_schema::hand`]:
//!   `"hand":"left"` on every JSON `sample`, `hello` and `status`,
//!   `left.index.pip` in every joint name, `/exoglove/left/...` on OSC).
//!   The hand reaches the datagram streams' [`Announcer`] when the
//!   pipeline starts ([`Publisher::start`]); until then the announcer
//!   holds its `hello`, so that no message of a two-glove run goes out
//!   without its hand.

use crate::state::LiveState;
use exoglove_core::{Angle, JointName};
use exoglove_force::HandLayout;
use exoglove_publish::{PublishError, Publisher};
use exoglove_schema::skeleton::with_skeleton_json;
use exoglove_schema::{
    Hand, HelloMsg, SampleMsg, SkeletonMsg, StatusMsg, hand, hello_json, sample_json, status_json,
};
use exoglove_skeleton::{RestPose, SkeletonError, SkeletonModel};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// A `hello` is repeated on the datagram streams at least this often while
/// samples flow (status ticks repeat it too).
pub const HELLO_INTERVAL: Duration = Duration::from_secs(1);

struct Streams {
    publishers: Vec<Box<dyn Publisher>>,
    /// The latest `hello` as the glove's description makes it.
    latest: Option<HelloMsg>,
    /// `latest` as the streams send it (of the hand, with its JSON).
    hello: Option<(HelloMsg, String)>,
    last_hello: Option<Instant>,
    errors: u64,
    /// The glove's hand in a two-glove run ([`Publisher::start`]).
    hand: Option<Hand>,
    /// Whether the pipeline started ([`Publisher::start`], or a sample or
    /// status came): `hello` is held until then.
    started: bool,
}

impl Streams {
    /// Makes the `hello` the streams send from `latest`, for the hand.
    fn make_hello(&mut self) {
        self.hello = self.latest.as_ref().map(|h| match self.hand {
            Some(hand) => (h.for_hand(hand), hand::hello_json(h, hand)),
            None => (h.clone(), hello_json(h)),
        });
    }

    fn start(&mut self) {
        self.started = true;
    }

    fn send_hello(&mut self) {
        if !self.started {
            return;
        }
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
                latest: None,
                hello: None,
                last_hello: None,
                errors: 0,
                hand: None,
                started: false,
            })),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Streams> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// A new `hello` (the start, a connection, a recalibration): sent now,
    /// or, before the pipeline started ([`Publisher::start`]), when it
    /// starts (the latest only). In a two-glove run it goes out of its hand
    /// ([`HelloMsg::for_hand`], `"hand"` first).
    pub fn hello(&self, hello: HelloMsg) {
        let mut s = self.lock();
        s.latest = Some(hello);
        s.make_hello();
        s.send_hello();
    }

    /// A status tick (about once a second): `status` to every stream, and
    /// the `hello` again. In a two-glove run, with `"hand"` first.
    pub fn status(&self, status: &StatusMsg) {
        let mut s = self.lock();
        s.start();
        let json = match s.hand {
            Some(h) => hand::status_json(status, h),
            None => status_json(status),
        };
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
        s.start();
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

    /// The pipeline starts: the streams learn their hand (a glove of two)
    /// and get the `hello` held so far.
    fn start(&mut self, hand: Option<Hand>) {
        let mut s = self.announcer.lock();
        if hand.is_some() {
            s.hand = hand;
        }
        let hand = s.hand;
        for p in &mut s.publishers {
            p.start(hand);
        }
        s.make_hello();
        s.start();
        s.send_hello();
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

    fn start(&mut self, hand: Option<Hand>) {
        for p in &mut self.inner {
            p.start(hand);
        }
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

/// Two hands in one run: every message of the publishers behind it names
/// the glove's hand ([`exoglove_schema::hand`]), so that both hands'
/// streams can share a target: a sample's joint names and `force.joints`
/// qualified (`left.index.pip`) and `"hand":"left"` first in its JSON; the
/// hand passed on at [`Publisher::start`] to the publishers behind it (the
/// datagram streams' `hello` and `status`, the OSC addresses); a `hello` or
/// `status` passed through it goes out of the hand too.
pub struct PrefixStage {
    /// The hand's name, `left` or `right` (or another prefix, whose names
    /// are qualified with it but whose messages name no hand).
    prefix: String,
    hand: Option<Hand>,
    inner: Vec<Box<dyn Publisher>>,
}

impl PrefixStage {
    /// The stage of the glove of `hand` in front of the publishers `inner`.
    pub fn for_hand(hand: Hand, inner: Vec<Box<dyn Publisher>>) -> PrefixStage {
        PrefixStage {
            prefix: hand.as_str().to_owned(),
            hand: Some(hand),
            inner,
        }
    }

    /// The stage of the hand named `prefix` (`left` or `right`:
    /// [`PrefixStage::for_hand`]); another prefix only qualifies the joint
    /// names with it (`PREFIX.finger.joint`).
    pub fn new(prefix: impl Into<String>, inner: Vec<Box<dyn Publisher>>) -> PrefixStage {
        let prefix = prefix.into();
        match Hand::parse(&prefix) {
            Some(h) => PrefixStage::for_hand(h, inner),
            None => PrefixStage {
                prefix,
                hand: None,
                inner,
            },
        }
    }

    /// `sample` as the publishers behind get it, with its JSON.
    fn renamed(&self, sample: &SampleMsg) -> (SampleMsg, String) {
        match self.hand {
            Some(h) => (sample.for_hand(h), hand::sample_json(sample, h)),
            None => {
                let mut s = sample.clone();
                s.joints = sample
                    .joints
                    .iter()
                    .map(|(k, v)| (format!("{}.{k}", self.prefix), *v))
                    .collect();
                let json = sample_json(&s);
                (s, json)
            }
        }
    }

    fn each(
        &mut self,
        mut f: impl FnMut(&mut dyn Publisher) -> Result<(), PublishError>,
    ) -> Result<(), PublishError> {
        let mut first_err = None;
        for p in &mut self.inner {
            if let Err(e) = f(p.as_mut()) {
                PublishError::keep(&mut first_err, e);
            }
        }
        first_err.map_or(Ok(()), Err)
    }
}

impl Publisher for PrefixStage {
    fn name(&self) -> &str {
        "hand-prefix"
    }

    fn start(&mut self, _hand: Option<Hand>) {
        let hand = self.hand;
        for p in &mut self.inner {
            p.start(hand);
        }
    }

    fn publish(&mut self, sample: &SampleMsg, _json: &str) -> Result<(), PublishError> {
        let (s, json) = self.renamed(sample);
        self.each(|p| p.publish(&s, &json))
    }

    fn publish_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
        _json: &str,
    ) -> Result<(), PublishError> {
        let (s, json) = self.renamed(sample);
        let json = with_skeleton_json(&json, skeleton);
        self.each(|p| p.publish_skeleton(&s, skeleton, &json))
    }

    fn flush(&mut self) -> Result<(), PublishError> {
        self.each(|p| p.flush())
    }

    fn hello(&mut self, hello: &HelloMsg, json: &str) -> Result<(), PublishError> {
        let (hello, json) = match self.hand {
            Some(h) => (hello.for_hand(h), hand::hello_json(hello, h)),
            None => (hello.clone(), json.to_owned()),
        };
        self.each(|p| p.hello(&hello, &json))
    }

    fn status(&mut self, status: &StatusMsg, json: &str) -> Result<(), PublishError> {
        let json = match self.hand {
            Some(h) => hand::status_json(status, h),
            None => json.to_owned(),
        };
        self.each(|p| p.status(status, &json))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_schema::{ForceMsg, JointInfo, JointValue};

    /// A publisher that keeps every line it is handed (and the OSC-like
    /// hand it was started with).
    #[derive(Clone, Default)]
    struct Lines(Arc<Mutex<Vec<String>>>, Arc<Mutex<Option<Option<Hand>>>>);

    impl Lines {
        fn take(&self) -> Vec<String> {
            std::mem::take(&mut *self.0.lock().unwrap())
        }
    }

    impl Publisher for Lines {
        fn name(&self) -> &str {
            "lines"
        }
        fn start(&mut self, hand: Option<Hand>) {
            *self.1.lock().unwrap() = Some(hand);
        }
        fn publish(&mut self, _: &SampleMsg, json: &str) -> Result<(), PublishError> {
            self.0.lock().unwrap().push(json.to_owned());
            Ok(())
        }
        fn hello(&mut self, _: &HelloMsg, json: &str) -> Result<(), PublishError> {
            self.0.lock().unwrap().push(json.to_owned());
            Ok(())
        }
        fn status(&mut self, _: &StatusMsg, json: &str) -> Result<(), PublishError> {
            self.0.lock().unwrap().push(json.to_owned());
            Ok(())
        }
    }

    fn hello() -> HelloMsg {
        HelloMsg::new(
            "0.1.0".into(),
            None,
            None,
            vec![JointInfo {
                name: "index.pip".into(),
                l1_mm: 30.0,
                h_mm: [22.0, 7.0, 25.0, 10.5],
                calibrated: false,
                e_max_deg: None,
            }],
        )
        .with_handedness(Hand::Left)
    }

    fn status() -> StatusMsg {
        StatusMsg {
            connected: true,
            rate_hz: 1000.0,
            drops: 0,
            corrupt_frames: 0,
            latency_p50_us: 40.0,
            latency_p99_us: 90.0,
            latency_max_us: 120.0,
            reconnects: 0,
            note: None,
            stop_latched: false,
            watchdog_trips: 0,
            session: 1,
            haptics: None,
        }
    }

    fn sample() -> SampleMsg {
        SampleMsg {
            seq: 5,
            session: 1,
            device_time_us: 5000,
            capture_ns: 10,
            publish_ns: 20,
            joints: BTreeMap::from([(
                "index.pip".to_owned(),
                JointValue {
                    theta_rad: 0.5,
                    alpha_rad: 1.0,
                    ok: true,
                },
            )]),
            forces_n: vec![0.0],
            force: Some(ForceMsg {
                mode: "active".into(),
                joints: vec!["index.pip".into()],
                setpoint_n: vec![0.0],
                measured_n: vec![0.0],
                pressure_kpa: vec![0.0],
                braked: vec![false],
                contacts: vec![],
                joint_mode: vec!["idle".into()],
                holder: None,
            }),
        }
    }

    #[test]
    fn every_datagram_of_a_glove_of_two_names_its_hand() {
        let lines = Lines::default();
        let announcer = Announcer::new(vec![Box::new(lines.clone())]);
        // Before the pipeline starts (a startup calibration): held.
        announcer.hello(hello());
        assert!(lines.take().is_empty());
        let mut stage = PrefixStage::new("left", vec![Box::new(announcer.publisher())]);
        stage.start(None);
        assert_eq!(*lines.1.lock().unwrap(), Some(Some(Hand::Left)));
        stage.publish(&sample(), &sample_json(&sample())).unwrap();
        announcer.status(&status());
        let got = lines.take();
        let v: Vec<serde_json::Value> = got
            .iter()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let types: Vec<&str> = v.iter().map(|m| m["type"].as_str().unwrap()).collect();
        assert_eq!(types, ["hello", "sample", "status", "hello"], "{got:?}");
        for l in &got {
            assert!(l.starts_with(r#"{"hand":"left","type":"#), "{l}");
        }
        assert_eq!(v[0]["joints"][0]["name"], "left.index.pip");
        assert!(v[1]["joints"]["left.index.pip"].is_object());
        assert_eq!(v[1]["force"]["joints"][0], "left.index.pip");
    }

    #[test]
    fn a_one_glove_run_sends_the_plain_messages() {
        let lines = Lines::default();
        let announcer = Announcer::new(vec![Box::new(lines.clone())]);
        let mut p = announcer.publisher();
        p.start(None);
        announcer.hello(hello());
        p.publish(&sample(), &sample_json(&sample())).unwrap();
        announcer.status(&status());
        assert_eq!(
            lines.take(),
            [
                hello_json(&hello()),
                sample_json(&sample()),
                status_json(&status()),
                hello_json(&hello())
            ]
        );
        assert_eq!(*lines.1.lock().unwrap(), Some(None));
    }
}
