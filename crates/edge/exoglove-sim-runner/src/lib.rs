//! # exoglove-sim-runner
//!
//! Puts the simulated glove (`exoglove_sim::SimDevice`) on a real line: the
//! slave side of a pseudo-terminal (what a USB-serial glove looks like to the
//! host) or a UDP port, in real time, on its own thread. The host opens it
//! with `exoglove-device`'s transports exactly as it opens a real glove.
//!
//! Its device time is the wall clock since the runner started, so a command
//! lands at a device time that depends on the host's timing. What the glove
//! streams does not: the simulated hand's clock starts with each stream
//! (`exoglove_sim::VirtualHand::start_clock`), and a sample is read at its
//! own device time however late this thread runs, so the same seed gives the
//! same samples, sample by sample.

use exoglove_protocol::{AckResult, Command, CommandBody, Decoder, Frame, FrameKind, encode};
use exoglove_sim::SimDevice;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serialport::TTYPort;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Where the simulator listens.
#[derive(Debug, Clone)]
pub enum SimEndpoint {
    /// A new pseudo-terminal. The host opens its slave path, or `link`, a
    /// symlink to it that stays the same when the simulator restarts.
    Pty {
        /// Optional stable symlink to the slave path.
        link: Option<PathBuf>,
    },
    /// A UDP port serving one host at a time: the first sender is the
    /// host, and it alone gets the samples. While it is heard from (hosts
    /// send a heartbeat every 15 ms) datagrams from any other address are
    /// dropped, except a Stop, which anyone may send: it is obeyed and
    /// acked to its sender (what `exoglove stop --device udp:...` does).
    /// Once the host has been silent for [`UDP_PEER_IDLE`], the next sender
    /// becomes the host. A stray sender can neither steal the stream nor
    /// command anything but a Stop.
    Udp {
        /// Address to bind (127.0.0.1 unless told otherwise).
        bind: SocketAddr,
    },
}

/// Faults the simulated line injects into what the glove sends, so that a
/// test (or a user) can watch the host count and skip them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LineFaults {
    /// Probability that a byte is replaced by a random byte.
    pub corrupt_probability: f64,
    /// Probability that a byte is dropped.
    pub drop_probability: f64,
    /// Seed of the fault generator.
    pub seed: u64,
}

/// Where the simulated glove writes what it received: one JSON line per
/// command, in device time, with the glove's state after it, and one per
/// watchdog trip. For tests and for watching a host:
///
/// ```text
/// {"device_time_us":1203,"seq":7,"command":"Stop","result":"Accepted","status":1541,"max_setpoint_kpa":0,"brakes":0}
/// {"device_time_us":9000,"event":"watchdog_trip","status":6,"max_setpoint_kpa":0,"brakes":0}
/// ```
///
/// `status` is the glove's status flags (protocol section 4), `result` its
/// answer (`Accepted` also for the commands it acknowledges only through
/// `ack_seq`). Lines are flushed as they are written.
pub type CommandLog = Box<dyn Write + Send>;

/// Most samples sent in one burst when the loop wakes late (25 ms at 10 kHz,
/// about what a USB CDC glove buffers).
const MAX_BURST: usize = 256;

/// The glove's transmit FIFO: 64 KiB, about 80 ms of samples at 10 kHz.
const TX_FIFO_BYTES: usize = 64 * 1024;

/// How long `stop` waits for the runner thread before giving up on it.
const STOP_GRACE: Duration = Duration::from_secs(2);

/// A running simulator.
pub struct SimHandle {
    device: Arc<Mutex<SimDevice>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<io::Result<()>>>,
    address: String,
    origin: Instant,
    link: Option<PathBuf>,
    // Keeps the pseudo-terminal's slave side open while no host has it, so
    // that the master does not see a hang-up between host connections; at
    // stop, it is drained so that a runner blocked writing can finish.
    slave: Option<TTYPort>,
}

/// Starts simulators.
pub struct SimRunner;

/// How long the UDP simulator's host may be silent before another sender
/// can take its place ([`SimEndpoint::Udp`]).
pub const UDP_PEER_IDLE: Duration = Duration::from_millis(500);

/// The UDP simulator's host: its address and when it was last heard.
struct UdpPeer {
    addr: SocketAddr,
    heard: Instant,
}

enum Line {
    Pty(TTYPort),
    Udp(UdpSocket, Option<UdpPeer>, Option<Foreign>),
}

/// The last datagram from a sender other than the UDP host.
struct Foreign {
    from: SocketAddr,
    bytes: Vec<u8>,
}

impl Line {
    fn read(&mut self, buf: &mut [u8], wait: Duration) -> io::Result<usize> {
        match self {
            Line::Pty(p) => {
                use serialport::SerialPort;
                p.set_timeout(wait.max(Duration::from_micros(50)))
                    .map_err(io::Error::other)?;
                match p.read(buf) {
                    Ok(n) => Ok(n),
                    Err(e)
                        if matches!(
                            e.kind(),
                            io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                        ) =>
                    {
                        Ok(0)
                    }
                    // EIO: no host has the slave open right now. Not an error for a device.
                    Err(e) if e.raw_os_error() == Some(5) => {
                        std::thread::sleep(wait);
                        Ok(0)
                    }
                    Err(e) => Err(e),
                }
            }
            Line::Udp(s, peer, foreign) => {
                s.set_read_timeout(Some(wait.max(Duration::from_micros(50))))?;
                match s.recv_from(buf) {
                    Ok((n, from)) => {
                        let now = Instant::now();
                        match peer {
                            Some(p) if p.addr == from => p.heard = now,
                            Some(p) if now.duration_since(p.heard) < UDP_PEER_IDLE => {
                                // Another sender: not our host. Only its Stop counts.
                                *foreign = Some(Foreign {
                                    from,
                                    bytes: buf[..n].to_vec(),
                                });
                                return Ok(0);
                            }
                            _ => {
                                *peer = Some(UdpPeer {
                                    addr: from,
                                    heard: now,
                                })
                            }
                        }
                        Ok(n)
                    }
                    Err(e)
                        if matches!(
                            e.kind(),
                            io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                        ) =>
                    {
                        Ok(0)
                    }
                    Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(0),
                    Err(e) => Err(e),
                }
            }
        }
    }

    /// Queues bytes in the glove's transmit FIFO and sends what the line
    /// takes now, without blocking for long. A FIFO that overflows (nobody
    /// reading for a while) drops its oldest whole frames, as a glove would.
    fn write(&mut self, bytes: &[u8], fifo: &mut Vec<u8>) -> io::Result<()> {
        match self {
            Line::Pty(p) => {
                use serialport::SerialPort;
                fifo.extend_from_slice(bytes);
                if fifo.len() > TX_FIFO_BYTES {
                    // Drop from the front up to a frame delimiter, so only whole frames go.
                    let cut = fifo.len() - TX_FIFO_BYTES;
                    let at = fifo[cut..]
                        .iter()
                        .position(|&b| b == 0)
                        .map_or(fifo.len(), |i| cut + i);
                    fifo.drain(..at);
                }
                p.set_timeout(Duration::from_micros(200))
                    .map_err(io::Error::other)?;
                while !fifo.is_empty() {
                    match p.write(fifo) {
                        Ok(0) => break,
                        Ok(n) => {
                            fifo.drain(..n);
                        }
                        Err(e)
                            if matches!(
                                e.kind(),
                                io::ErrorKind::TimedOut
                                    | io::ErrorKind::WouldBlock
                                    | io::ErrorKind::Interrupted
                            ) =>
                        {
                            break;
                        }
                        Err(e) if e.raw_os_error() == Some(5) => break,
                        Err(e) => return Err(e),
                    }
                }
                let _ = p.flush();
                Ok(())
            }
            Line::Udp(s, Some(peer), _) => {
                // Keep datagrams well under a typical MTU.
                for chunk in bytes.chunks(1400) {
                    match s.send_to(chunk, peer.addr) {
                        Ok(_) => {}
                        Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {}
                        Err(e) => return Err(e),
                    }
                }
                Ok(())
            }
            Line::Udp(_, None, _) => Ok(()),
        }
    }

    /// A datagram from a sender other than the UDP host, if one came.
    fn take_foreign(&mut self) -> Option<Foreign> {
        match self {
            Line::Udp(_, _, foreign) => foreign.take(),
            Line::Pty(_) => None,
        }
    }

    /// Sends `bytes` to `to` (UDP only).
    fn send_to(&self, bytes: &[u8], to: SocketAddr) -> io::Result<()> {
        if let Line::Udp(s, _, _) = self {
            match s.send_to(bytes, to) {
                Ok(_) => {}
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}

impl SimRunner {
    /// Starts `device` on `endpoint` in real time on a new thread.
    pub fn start(device: SimDevice, endpoint: SimEndpoint) -> io::Result<SimHandle> {
        Self::start_with_faults(device, endpoint, LineFaults::default())
    }

    /// Like [`SimRunner::start`], with a noisy line.
    pub fn start_with_faults(
        device: SimDevice,
        endpoint: SimEndpoint,
        faults: LineFaults,
    ) -> io::Result<SimHandle> {
        Self::start_logged(device, endpoint, faults, None)
    }

    /// Like [`SimRunner::start_with_faults`], writing every command the
    /// glove receives to `log` ([`CommandLog`]).
    pub fn start_logged(
        device: SimDevice,
        endpoint: SimEndpoint,
        faults: LineFaults,
        log: Option<CommandLog>,
    ) -> io::Result<SimHandle> {
        let (line, address, slave, link) = match endpoint {
            SimEndpoint::Pty { link } => {
                let (master, slave) = TTYPort::pair().map_err(io::Error::other)?;
                let path = {
                    use serialport::SerialPort;
                    slave.name().unwrap_or_default()
                };
                if let Some(l) = &link {
                    let _ = std::fs::remove_file(l);
                    std::os::unix::fs::symlink(&path, l)?;
                }
                (Line::Pty(master), path, Some(slave), link)
            }
            SimEndpoint::Udp { bind } => {
                let s = UdpSocket::bind(bind)?;
                let addr = s.local_addr()?.to_string();
                (Line::Udp(s, None, None), addr, None, None)
            }
        };
        let device = Arc::new(Mutex::new(device));
        let stop = Arc::new(AtomicBool::new(false));
        let origin = Instant::now();
        let thread = {
            let device = Arc::clone(&device);
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name("exoglove-sim".into())
                .spawn(move || run_loop(line, &device, &stop, origin, faults, log))?
        };
        Ok(SimHandle {
            device,
            stop,
            thread: Some(thread),
            address,
            origin,
            link,
            slave,
        })
    }
}

fn lock(device: &Mutex<SimDevice>) -> MutexGuard<'_, SimDevice> {
    // A panic while holding the lock leaves a usable device state.
    device
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

fn micros_since(origin: Instant) -> u64 {
    u64::try_from(origin.elapsed().as_micros()).unwrap_or(u64::MAX)
}

fn run_loop(
    mut line: Line,
    device: &Mutex<SimDevice>,
    stop: &AtomicBool,
    origin: Instant,
    faults: LineFaults,
    mut log: Option<CommandLog>,
) -> io::Result<()> {
    let mut rng = ChaCha8Rng::seed_from_u64(faults.seed);
    let noisy = faults.corrupt_probability > 0.0 || faults.drop_probability > 0.0;
    let mut decoder = Decoder::new();
    let mut buf = vec![0u8; 4096];
    let mut frames: Vec<Frame> = Vec::with_capacity(MAX_BURST + 8);
    let mut bytes = Vec::with_capacity(64 * 1024);
    let mut fifo: Vec<u8> = Vec::with_capacity(TX_FIFO_BYTES + 64 * 1024);
    while !stop.load(Ordering::Relaxed) {
        let now = micros_since(origin);
        let wait_us = {
            let d = lock(device);
            if d.streaming() {
                d.next_sample_us().saturating_sub(now).min(1000)
            } else {
                1000
            }
        };
        let n = line.read(&mut buf, Duration::from_micros(wait_us))?;
        let now = micros_since(origin);
        if let Some(f) = line.take_foreign() {
            // Anyone may stop the glove; nothing else from a stranger.
            let mut replies = Vec::new();
            {
                let mut d = lock(device);
                for frame in Decoder::new().push(&f.bytes).flatten() {
                    if let Frame::Command(c) = &frame
                        && matches!(c.body, CommandBody::Stop)
                    {
                        let before = replies.len();
                        d.handle(&frame, now, &mut replies);
                        if let Some(w) = log.as_mut() {
                            log_command(w, &d, c, &replies[before..], now);
                        }
                    }
                }
            }
            let mut out = Vec::new();
            for r in replies.iter().filter(|r| matches!(r, Frame::Ack(_))) {
                encode(r, &mut out);
            }
            if !out.is_empty() {
                line.send_to(&out, f.from)?;
            }
        }
        frames.clear();
        {
            let mut d = lock(device);
            // Samples due before these commands go out first, read at their
            // own device times: a command never changes an earlier sample,
            // so the stream does not depend on how late this thread runs.
            if n > 0 {
                d.catch_up(now, &mut frames);
            }
            // Damaged command frames are skipped; the decoder counts them.
            for f in decoder.push(&buf[..n]).flatten() {
                let before = frames.len();
                d.handle(&f, now, &mut frames);
                if let (Some(w), Frame::Command(c)) = (log.as_mut(), &f) {
                    log_command(w, &d, c, &frames[before..], now);
                }
            }
            let trips = d.watchdog_trips().len();
            d.poll(now, &mut frames, MAX_BURST);
            if let Some(w) = log.as_mut() {
                if d.watchdog_trips().len() > trips {
                    let _ = writeln!(
                        w,
                        "{{\"device_time_us\":{now},\"event\":\"watchdog_trip\",{}}}",
                        state_json(&d)
                    );
                }
                let _ = w.flush();
            }
        }
        if frames.is_empty() {
            if !fifo.is_empty() {
                line.write(&[], &mut fifo)?;
            }
        } else {
            bytes.clear();
            for f in &frames {
                encode(f, &mut bytes);
            }
            if noisy {
                bytes.retain(|_| rng.random::<f64>() >= faults.drop_probability);
                for b in &mut bytes {
                    if rng.random::<f64>() < faults.corrupt_probability {
                        *b = rng.random();
                    }
                }
            }
            line.write(&bytes, &mut fifo)?;
        }
    }
    Ok(())
}

/// The glove's state for a [`CommandLog`] line.
fn state_json(d: &SimDevice) -> String {
    let max_kpa = d.setpoints_kpa().iter().copied().fold(0.0_f64, f64::max);
    format!(
        "\"status\":{},\"max_setpoint_kpa\":{max_kpa},\"brakes\":{}",
        d.status().bits(),
        d.brakes().bits()
    )
}

/// One [`CommandLog`] line: the command, the glove's answer (its Ack among
/// `replies`, else accepted) and its state after it.
fn log_command(w: &mut CommandLog, d: &SimDevice, c: &Command, replies: &[Frame], now_us: u64) {
    let result = replies
        .iter()
        .find_map(|f| match f {
            Frame::Ack(a) if a.seq == c.seq => Some(a.result),
            _ => None,
        })
        .unwrap_or(AckResult::Accepted);
    let kind: FrameKind = c.body.kind();
    let _ = writeln!(
        w,
        "{{\"device_time_us\":{now_us},\"seq\":{},\"command\":\"{kind:?}\",\"result\":\"{result:?}\",{}}}",
        c.seq,
        state_json(d)
    );
}

impl SimHandle {
    /// The path (pseudo-terminal) or address (UDP) the host connects to.
    pub fn address(&self) -> &str {
        &self.address
    }

    /// The stable symlink, if one was asked for.
    pub fn link(&self) -> Option<&PathBuf> {
        self.link.as_ref()
    }

    /// Device time now, microseconds.
    pub fn now_us(&self) -> u64 {
        micros_since(self.origin)
    }

    /// Locks the simulated device (to place fingers, read the truth).
    pub fn device(&self) -> MutexGuard<'_, SimDevice> {
        lock(&self.device)
    }

    /// Whether the runner thread is still alive.
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stops the simulator and waits for its thread.
    pub fn stop(mut self) -> io::Result<()> {
        self.stop_inner()
    }

    fn stop_inner(&mut self) -> io::Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(l) = &self.link {
            let _ = std::fs::remove_file(l);
        }
        let Some(t) = self.thread.take() else {
            return Ok(());
        };
        // Regression: with no host reading the pseudo-terminal any more (its
        // session closed, or the process leaving on an error), the runner
        // could sit in a blocking write of its transmit FIFO forever, and
        // joining it hung the process. Read and discard what it writes until
        // it sees the stop flag; give up on it after STOP_GRACE.
        let deadline = Instant::now() + STOP_GRACE;
        let mut buf = [0u8; 4096];
        while !t.is_finished() && Instant::now() < deadline {
            match self.slave.as_mut() {
                Some(slave) => {
                    use serialport::SerialPort;
                    let _ = slave.set_timeout(Duration::from_millis(5));
                    let _ = slave.read(&mut buf);
                }
                None => std::thread::sleep(Duration::from_millis(1)),
            }
        }
        if !t.is_finished() {
            return Err(io::Error::other(format!(
                "simulator thread did not stop within {} s",
                STOP_GRACE.as_secs()
            )));
        }
        t.join()
            .unwrap_or_else(|_| Err(io::Error::other("simulator thread panicked")))
    }
}

impl Drop for SimHandle {
    fn drop(&mut self) {
        let _ = self.stop_inner();
    }
}
