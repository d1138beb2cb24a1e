//! [`Hub`]: where the synchronous pipeline hands messages to the server.
//!
//! Every call is non-blocking: a message goes into a bounded
//! [`tokio::sync::broadcast`] ring that each WebSocket client reads at its
//! own pace. A client too slow to keep up *lags*: it skips the oldest
//! messages (counted in [`Hub::lagged_messages`]) and is sent the current
//! `hello` and `status` again; it never holds the pipeline back.

use axum::extract::ws::Utf8Bytes;
use exoglove_publish::{PublishError, Publisher};
use exoglove_schema::{Hand, HelloMsg, SampleMsg, StatusMsg, hand, hello_json, status_json};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, RwLock};
use tokio::sync::broadcast;

/// Messages buffered per client before a slow client starts to lag (about
/// a second of samples at 1 kHz).
pub const DEFAULT_CAPACITY: usize = 1024;

/// A message on its way to the clients, serialised once for all of them.
#[derive(Debug, Clone)]
pub(crate) enum Outgoing {
    Sample(Utf8Bytes),
    Hello(Utf8Bytes),
    Status(Utf8Bytes),
}

#[derive(Debug)]
struct Inner {
    tx: broadcast::Sender<Outgoing>,
    /// The latest `hello` and `status` by hand (`""`: the one glove).
    hello: RwLock<BTreeMap<String, Utf8Bytes>>,
    status: RwLock<BTreeMap<String, Utf8Bytes>>,
    lagged: AtomicU64,
    samples: AtomicU64,
}

/// The live stream's fan-out point. Cheap to clone (an `Arc`); every clone
/// feeds the same clients.
#[derive(Debug, Clone)]
pub struct Hub {
    inner: Arc<Inner>,
    /// The hand of a view ([`Hub::for_hand`]); `None`: the one glove.
    hand: Option<Hand>,
}

impl Default for Hub {
    fn default() -> Self {
        Hub::new()
    }
}

impl Hub {
    /// A hub buffering [`DEFAULT_CAPACITY`] messages per client.
    pub fn new() -> Hub {
        Hub::with_capacity(DEFAULT_CAPACITY)
    }

    /// A hub buffering `capacity` messages per client (at least 1).
    pub fn with_capacity(capacity: usize) -> Hub {
        let (tx, _) = broadcast::channel(capacity.max(1));
        Hub {
            inner: Arc::new(Inner {
                tx,
                hello: RwLock::new(BTreeMap::new()),
                status: RwLock::new(BTreeMap::new()),
                lagged: AtomicU64::new(0),
                samples: AtomicU64::new(0),
            }),
            hand: None,
        }
    }

    /// The view of this hub for one glove of two (`hand`: `left` or
    /// `right`; another name gives the one glove's view): its messages go
    /// to the same clients, each as a glove of two sends it
    /// ([`exoglove_schema::hand`]: `"hand"` first, its `hello`'s joints
    /// named `HAND.finger.joint`). The samples handed to a view must
    /// already name their joints so (the run's prefix stage does, and tags
    /// them too).
    pub fn for_hand(&self, hand: Hand) -> Hub {
        Hub {
            inner: Arc::clone(&self.inner),
            hand: Some(hand),
        }
    }

    /// The hand of this view ([`Hub::for_hand`]).
    pub fn hand(&self) -> Option<&str> {
        self.hand.map(Hand::as_str)
    }

    fn key(&self) -> String {
        self.hand().unwrap_or_default().to_owned()
    }

    /// `json` (a JSON object) with `"hand"` first, for a view (once).
    fn tagged(&self, json: &str) -> Utf8Bytes {
        match self.hand {
            Some(h) => Utf8Bytes::from(hand::tag(json, h)),
            None => Utf8Bytes::from(json),
        }
    }

    /// Publishes one sample, already serialised as tagged JSON
    /// (`{"type":"sample",...}`, as [`exoglove_schema::sample_json`]
    /// makes it). Never blocks; with no client connected it is dropped.
    pub fn publish_json(&self, json: Arc<str>) {
        self.publish_str(&json);
    }

    /// As [`Hub::publish_json`], from a borrowed string.
    pub fn publish_str(&self, json: &str) {
        self.inner.samples.fetch_add(1, Ordering::Relaxed);
        if self.inner.tx.receiver_count() == 0 {
            return;
        }
        // No receivers is the only error, and it means nobody is listening.
        let _ = self.inner.tx.send(Outgoing::Sample(self.tagged(json)));
    }

    /// Sets the `hello` every client gets on connect, and sends it to the
    /// clients already connected (the calibration changed).
    pub fn set_hello(&self, hello: HelloMsg) {
        let json = match self.hand {
            None => Utf8Bytes::from(hello_json(&hello)),
            Some(h) => Utf8Bytes::from(hand::hello_json(&hello, h)),
        };
        store(&self.inner.hello, self.key(), json.clone());
        let _ = self.inner.tx.send(Outgoing::Hello(json));
    }

    /// Sets the latest `status` (sent on connect too) and sends it.
    pub fn set_status(&self, status: StatusMsg) {
        let json = match self.hand {
            None => Utf8Bytes::from(status_json(&status)),
            Some(h) => Utf8Bytes::from(hand::status_json(&status, h)),
        };
        store(&self.inner.status, self.key(), json.clone());
        let _ = self.inner.tx.send(Outgoing::Status(json));
    }

    /// WebSocket clients connected now.
    pub fn clients(&self) -> usize {
        self.inner.tx.receiver_count()
    }

    /// Messages skipped by slow clients since start, summed over clients.
    pub fn lagged_messages(&self) -> u64 {
        self.inner.lagged.load(Ordering::Relaxed)
    }

    /// Samples handed to [`Hub::publish_json`] since start.
    pub fn samples_published(&self) -> u64 {
        self.inner.samples.load(Ordering::Relaxed)
    }

    /// A [`Publisher`] that forwards into this hub (name `websocket`).
    pub fn publisher(&self) -> HubPublisher {
        HubPublisher { hub: self.clone() }
    }

    pub(crate) fn subscribe(&self) -> broadcast::Receiver<Outgoing> {
        self.inner.tx.subscribe()
    }

    /// Every hand's `hello`, then every hand's `status`: what a client
    /// gets on connect (and again when it lagged).
    pub(crate) fn greeting(&self) -> Vec<Utf8Bytes> {
        let mut v = load(&self.inner.hello);
        v.extend(load(&self.inner.status));
        v
    }

    pub(crate) fn count_lagged(&self, n: u64) {
        self.inner.lagged.fetch_add(n, Ordering::Relaxed);
    }
}

fn store(slot: &RwLock<BTreeMap<String, Utf8Bytes>>, key: String, value: Utf8Bytes) {
    // A poisoned lock only means a writer panicked mid-insertion; the map
    // still holds whole values, so carry on with it.
    slot.write()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .insert(key, value);
}

fn load(slot: &RwLock<BTreeMap<String, Utf8Bytes>>) -> Vec<Utf8Bytes> {
    slot.read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .values()
        .cloned()
        .collect()
}

/// The WebSocket publisher: forwards samples, `hello` and `status` into a
/// [`Hub`]. Never fails and never blocks.
#[derive(Debug, Clone)]
pub struct HubPublisher {
    hub: Hub,
}

impl Publisher for HubPublisher {
    fn name(&self) -> &str {
        "websocket"
    }

    fn publish(&mut self, _sample: &SampleMsg, json: &str) -> Result<(), PublishError> {
        self.hub.publish_str(json);
        Ok(())
    }

    fn hello(&mut self, hello: &HelloMsg, _json: &str) -> Result<(), PublishError> {
        self.hub.set_hello(hello.clone());
        Ok(())
    }

    fn status(&mut self, status: &StatusMsg, _json: &str) -> Result<(), PublishError> {
        self.hub.set_status(status.clone());
        Ok(())
    }
}
