//! One WebSocket client of the live stream: its slot among
//! [`MAX_WS_CLIENTS`], and the loop that feeds it for as long as it reads.
//!
//! A client that stops reading cannot be told apart, from the server's
//! side of the socket, from one that reads slowly: what the server sees is
//! a send that does not complete (its queue and the socket's buffers are
//! full) and a ping that is not answered (a client answers one only when
//! it reads up to it; one holding a half-sent frame cannot answer at all).
//! Either, for a bounded time ([`WS_SEND_TIMEOUT`], [`WS_READ_TIMEOUT`]),
//! closes the client and frees its slot, with a line on stderr. Pings go
//! out only while slots are scarce (every ordinary one is taken), so a
//! client of a server with room never sees one. One slot of the
//! [`MAX_WS_CLIENTS`] is kept for a new page: a client that gets it is
//! pinged at once, must answer within [`WS_RESERVE_PROBATION`], and moves
//! to an ordinary slot as soon as one is free.

use crate::hub::{Hub, Outgoing};
use crate::request::{
    MAX_WS_CLIENTS, WS_PING_INTERVAL, WS_READ_TIMEOUT, WS_RESERVE_PROBATION, WS_SEND_TIMEOUT,
};
use axum::extract::ws::{CloseFrame, Message, WebSocket};
use futures_util::stream::{SplitSink, SplitStream};
use futures_util::{FutureExt, SinkExt, StreamExt};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::broadcast::error::RecvError;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, watch};

/// How long a client stopped by the server has to answer its close frame
/// (the closing handshake) before its socket is closed anyway; also how
/// long the close frame of a client closed for not reading may take to go
/// out.
const CLOSE_REPLY_WAIT: Duration = Duration::from_millis(250);

/// Most frames a client has sent that are read at one ping before the
/// client is judged (a client flooding pings is not read forever).
const DRAIN_MAX_FRAMES: usize = 64;

/// The [`MAX_WS_CLIENTS`] slots: all but one for any client, the last
/// kept for a new page.
#[derive(Debug)]
pub(crate) struct Slots {
    open: Arc<Semaphore>,
    reserve: Arc<Semaphore>,
}

impl Slots {
    pub(crate) fn new() -> Slots {
        Slots {
            open: Arc::new(Semaphore::new(MAX_WS_CLIENTS - 1)),
            reserve: Arc::new(Semaphore::new(1)),
        }
    }

    /// A slot for a new client: an ordinary one, else the kept one, else
    /// `None` (every slot is taken).
    pub(crate) fn take(&self) -> Option<Slot> {
        if let Ok(permit) = Arc::clone(&self.open).try_acquire_owned() {
            return Some(Slot {
                _permit: permit,
                reserved: false,
                open: Arc::clone(&self.open),
            });
        }
        let permit = Arc::clone(&self.reserve).try_acquire_owned().ok()?;
        Some(Slot {
            _permit: permit,
            reserved: true,
            open: Arc::clone(&self.open),
        })
    }
}

/// A client's place; dropping it frees the place.
#[derive(Debug)]
pub(crate) struct Slot {
    _permit: OwnedSemaphorePermit,
    /// On the slot kept for a new page.
    reserved: bool,
    open: Arc<Semaphore>,
}

impl Slot {
    /// True while the slots are scarce: this client is on the kept one, or
    /// every ordinary one is taken. Clients are pinged then.
    fn scarce(&self) -> bool {
        self.reserved || self.open.available_permits() == 0
    }

    /// Moves a client on the kept slot to an ordinary one, if one is free,
    /// so that the kept one is there for the next page.
    fn settle(&mut self) {
        if self.reserved
            && let Ok(permit) = Arc::clone(&self.open).try_acquire_owned()
        {
            self._permit = permit;
            self.reserved = false;
        }
    }
}

/// What a client is fed, and how it answers haptics commands.
pub(crate) struct Client<'a, H> {
    pub hub: &'a Hub,
    pub stop: watch::Receiver<bool>,
    /// Least interval between two samples (`?max_rate_hz`).
    pub min_interval: Option<Duration>,
    /// `ws #N`, for the log and the haptics holder's name.
    pub key: &'a str,
    /// A text message from the client (a haptics command) -> its answer.
    pub haptics: H,
    pub slot: Slot,
}

/// Why a client's loop ended.
enum End {
    /// The client closed or its connection failed: nothing more to send.
    Gone,
    /// The server is stopping: the client is told so.
    Stopping,
    /// It does not read (the reason, for the log): closed to free its slot.
    NotReading(String),
}

type Sink = SplitSink<WebSocket, Message>;
type Incoming = SplitStream<WebSocket>;

/// One message out, within [`WS_SEND_TIMEOUT`].
async fn send(sink: &mut Sink, message: Message) -> Result<(), End> {
    match tokio::time::timeout(WS_SEND_TIMEOUT, sink.send(message)).await {
        Ok(Ok(())) => Ok(()),
        Ok(Err(_)) => Err(End::Gone),
        Err(_) => Err(End::NotReading(format!(
            "a message to it waited {} s to go out (it does not read its stream)",
            WS_SEND_TIMEOUT.as_secs()
        ))),
    }
}

/// Runs one client until it closes, stops reading, or the server stops.
pub(crate) async fn run<H: Fn(&str) -> String>(socket: WebSocket, client: Client<'_, H>) {
    let (mut sink, mut incoming) = socket.split();
    let mut feed = Feed {
        client,
        answered: false,
        pinged: None,
    };
    match feed.run(&mut sink, &mut incoming).await {
        End::Gone => {}
        End::NotReading(why) => {
            log!(
                "exoglove-server: closed WebSocket client {}: {why}; its slot is free again",
                feed.client.key
            );
            // A best effort: its buffers may be full.
            let close = Message::Close(Some(CloseFrame {
                code: 1008,
                reason: "not reading the stream: closed to free its slot".into(),
            }));
            let _ = tokio::time::timeout(CLOSE_REPLY_WAIT, sink.send(close)).await;
        }
        End::Stopping => {
            let sent = tokio::time::timeout(
                CLOSE_REPLY_WAIT,
                sink.send(Message::Close(Some(CloseFrame {
                    code: 1001,
                    reason: "exoglove server stopping".into(),
                }))),
            )
            .await;
            if matches!(sent, Ok(Ok(()))) {
                // The closing handshake: read until the client's own close, so the
                // socket is not closed on data it sent (which would reset it).
                let _ = tokio::time::timeout(CLOSE_REPLY_WAIT, async {
                    while let Some(Ok(msg)) = incoming.next().await {
                        if matches!(msg, Message::Close(_)) {
                            break;
                        }
                    }
                })
                .await;
            }
        }
    }
}

struct Feed<'a, H> {
    client: Client<'a, H>,
    /// The client has answered a ping.
    answered: bool,
    /// When the first of the pings it has not answered went out.
    pinged: Option<Instant>,
}

impl<H: Fn(&str) -> String> Feed<'_, H> {
    async fn run(&mut self, sink: &mut Sink, incoming: &mut Incoming) -> End {
        match self.feed(sink, incoming).await {
            Ok(()) => End::Stopping,
            Err(end) => end,
        }
    }

    /// `hello` and `status` first, then the stream, the client's messages
    /// and, while slots are scarce, a ping every [`WS_PING_INTERVAL`]; `Ok`
    /// when the server stops.
    async fn feed(&mut self, sink: &mut Sink, incoming: &mut Incoming) -> Result<(), End> {
        let connected = Instant::now();
        // Subscribe before reading the stored hello, so nothing falls between.
        let mut rx = self.client.hub.subscribe();
        for text in self.client.hub.greeting() {
            send(sink, Message::Text(text)).await?;
        }
        // The first tick is at once: a client on the kept slot is pinged
        // right after its greeting.
        let mut ping = tokio::time::interval(WS_PING_INTERVAL);
        ping.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        // Thinning: a sample goes out when it is due; the due time advances by
        // the interval but never lags more than two intervals behind, so the
        // average rate reaches max_rate_hz even when the pipeline publishes in
        // bursts, and a pause never turns into a flood.
        let mut next_due: Option<Instant> = None;
        let mut stop = self.client.stop.clone();
        // The server may have been stopped while hello and status went out: the
        // client is told so rather than dropped without a close frame.
        while !*stop.borrow_and_update() {
            tokio::select! {
                msg = rx.recv() => {
                    let text = match msg {
                        Ok(Outgoing::Sample(text)) => {
                            if let Some(min) = self.client.min_interval {
                                let now = Instant::now();
                                let due = next_due.unwrap_or(now);
                                if now < due {
                                    continue;
                                }
                                next_due = Some((due + min).max(now.checked_sub(2 * min).unwrap_or(now)));
                            }
                            text
                        }
                        Ok(Outgoing::Hello(text) | Outgoing::Status(text)) => text,
                        Err(RecvError::Lagged(n)) => {
                            // Too slow: skipped n messages. Resend the state it may have missed.
                            self.client.hub.count_lagged(n);
                            for text in self.client.hub.greeting() {
                                send(sink, Message::Text(text)).await?;
                            }
                            continue;
                        }
                        Err(RecvError::Closed) => return Ok(()),
                    };
                    send(sink, Message::Text(text)).await?;
                }
                msg = incoming.next() => self.heard(msg, sink).await?,
                _ = ping.tick() => self.check(connected, sink, incoming).await?,
                changed = stop.changed() => {
                    // A closed channel means the server is gone too.
                    if changed.is_err() {
                        return Ok(());
                    }
                }
            }
        }
        Ok(())
    }

    /// A frame from the client: a pong answers our ping (it reads), and a
    /// text message is a haptics command. Pings are answered by the
    /// library. A text message carries the run's token itself, the Host
    /// and Origin were checked at the upgrade, and its size is capped
    /// (`MAX_WS_MESSAGE_BYTES`). Anything else is ignored.
    async fn heard(
        &mut self,
        msg: Option<Result<Message, axum::Error>>,
        sink: &mut Sink,
    ) -> Result<(), End> {
        let msg = match msg {
            Some(Ok(Message::Close(_)) | Err(_)) | None => return Err(End::Gone),
            Some(Ok(msg)) => msg,
        };
        match msg {
            Message::Pong(_) => {
                self.answered = true;
                self.pinged = None;
                self.client.slot.settle();
            }
            Message::Text(text) => {
                let ack = (self.client.haptics)(text.as_str());
                send(sink, Message::Text(ack.into())).await?;
            }
            _ => {}
        }
        Ok(())
    }

    /// At every tick: the frames already received count (however long the
    /// server's own sends took), then a client that has not answered a
    /// ping for too long is closed, and, while slots are scarce, the
    /// others are pinged.
    async fn check(
        &mut self,
        connected: Instant,
        sink: &mut Sink,
        incoming: &mut Incoming,
    ) -> Result<(), End> {
        for _ in 0..DRAIN_MAX_FRAMES {
            let Some(msg) = incoming.next().now_or_never() else {
                break;
            };
            self.heard(msg, sink).await?;
        }
        self.client.slot.settle();
        if self.client.slot.reserved
            && !self.answered
            && connected.elapsed() >= WS_RESERVE_PROBATION
        {
            return Err(End::NotReading(format!(
                "it took the slot kept for a new page and answered no ping within {} s",
                WS_RESERVE_PROBATION.as_secs()
            )));
        }
        if self
            .pinged
            .is_some_and(|at| at.elapsed() >= WS_READ_TIMEOUT)
        {
            return Err(End::NotReading(format!(
                "it answered no ping for {} s (it does not read, or holds a half-sent frame)",
                WS_READ_TIMEOUT.as_secs()
            )));
        }
        if !self.client.slot.scarce() {
            return Ok(());
        }
        self.pinged.get_or_insert_with(Instant::now);
        send(sink, Message::Ping(Default::default())).await
    }
}
