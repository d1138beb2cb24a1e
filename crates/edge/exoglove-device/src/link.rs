//! Transports: a byte pipe to the glove with a read timeout.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Where the glove is, as given on the command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DeviceSpec {
    /// `serial:PATH`: a serial port or pseudo-terminal.
    Serial(PathBuf),
    /// `udp:HOST:PORT`: a networked glove or simulator.
    Udp(String),
    /// `sim`: an in-process simulated glove on a pseudo-terminal.
    Sim,
}

/// A transport error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LinkError {
    /// The device string is not `serial:PATH`, `udp:HOST:PORT` or `sim`.
    #[error("--device {given:?}: expected serial:PATH, udp:HOST:PORT or sim")]
    BadSpec {
        /// What was given.
        given: String,
    },
    /// Opening the serial port failed.
    #[error("cannot open serial port {path}: {message}")]
    SerialOpen {
        /// The port.
        path: PathBuf,
        /// What the OS said.
        message: String,
    },
    /// Resolving or binding a UDP address failed.
    #[error("udp {addr}: {source}")]
    Udp {
        /// The address.
        addr: String,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
}

impl std::str::FromStr for DeviceSpec {
    type Err = LinkError;
    fn from_str(s: &str) -> Result<Self, LinkError> {
        let bad = || LinkError::BadSpec {
            given: s.to_owned(),
        };
        if s == "sim" {
            Ok(DeviceSpec::Sim)
        } else if let Some(p) = s.strip_prefix("serial:") {
            if p.is_empty() {
                return Err(bad());
            }
            Ok(DeviceSpec::Serial(PathBuf::from(p)))
        } else if let Some(a) = s.strip_prefix("udp:") {
            if !a.contains(':') {
                return Err(bad());
            }
            Ok(DeviceSpec::Udp(a.to_owned()))
        } else {
            Err(bad())
        }
    }
}

/// A byte pipe to a glove.
pub trait Link: Send {
    /// Reads what has arrived, waiting at most the link's timeout.
    /// `Ok(0)` means nothing arrived in time; an error means the link is gone.
    fn recv(&mut self, buf: &mut [u8]) -> io::Result<usize>;
    /// Sends all of `bytes` (one or more encoded frames).
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// For messages: `serial:/dev/pts/3`.
    fn describe(&self) -> String;
}

/// How long [`SerialLink`]'s send keeps writing to a glove that reads late
/// before it calls the link lost.
pub const SEND_DEADLINE: Duration = Duration::from_millis(1000);

/// A serial port (or the slave side of a pseudo-terminal).
pub struct SerialLink {
    port: serialport::TTYPort,
    path: PathBuf,
}

impl SerialLink {
    /// Opens `path` raw, 8N1, exclusive, with read timeout `timeout`, and
    /// discards anything already buffered (stale samples from before we came).
    pub fn open(path: &Path, timeout: Duration) -> Result<SerialLink, LinkError> {
        let err = |e: serialport::Error| LinkError::SerialOpen {
            path: path.to_owned(),
            message: e.to_string(),
        };
        // The baud rate is irrelevant on a pseudo-terminal and on USB CDC-ACM
        // gloves; 921600 is what a UART glove at 10 kHz needs.
        let port = serialport::new(path.to_string_lossy(), 921_600)
            .timeout(timeout)
            .open_native()
            .map_err(err)?;
        use serialport::SerialPort;
        port.clear(serialport::ClearBuffer::All).map_err(err)?;
        Ok(SerialLink {
            port,
            path: path.to_owned(),
        })
    }

    /// Wraps an already-open port (e.g. one end of [`serialport::TTYPort::pair`]).
    pub fn from_port(port: serialport::TTYPort, path: PathBuf) -> SerialLink {
        SerialLink { port, path }
    }
}

impl Link for SerialLink {
    fn recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.port.read(buf) {
            Ok(0) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "serial line closed",
            )),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(0),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        // The port's timeout (tens of ms, for reads) also bounds each
        // write. A glove that reads late for a moment (a busy machine, a
        // USB hiccup) fills the line's buffer and a write times out: that is
        // not a lost link, so the write goes on until SEND_DEADLINE. A
        // glove gone for longer than that is gone.
        let deadline = std::time::Instant::now() + SEND_DEADLINE;
        let mut rest = bytes;
        while !rest.is_empty() {
            match self.port.write(rest) {
                Ok(0) => {
                    return Err(io::Error::new(
                        io::ErrorKind::WriteZero,
                        "serial line accepts no bytes",
                    ));
                }
                Ok(n) => rest = &rest[n..],
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                    ) && std::time::Instant::now() < deadline => {}
                Err(e) => return Err(e),
            }
        }
        self.port.flush()
    }

    fn describe(&self) -> String {
        format!("serial:{}", self.path.display())
    }
}

/// A UDP peer: datagrams carry one or more encoded frames.
pub struct UdpLink {
    socket: UdpSocket,
    peer: SocketAddr,
}

impl UdpLink {
    /// Binds an ephemeral port on the matching loopback/any address and
    /// talks to `addr` (`HOST:PORT`).
    pub fn connect(addr: &str, timeout: Duration) -> Result<UdpLink, LinkError> {
        let udp = |source| LinkError::Udp {
            addr: addr.to_owned(),
            source,
        };
        let peer = addr
            .to_socket_addrs()
            .map_err(udp)?
            .next()
            .ok_or_else(|| udp(io::Error::new(io::ErrorKind::NotFound, "no address")))?;
        let local: SocketAddr = if peer.ip().is_loopback() {
            if peer.is_ipv4() {
                "127.0.0.1:0"
            } else {
                "[::1]:0"
            }
        } else if peer.is_ipv4() {
            "0.0.0.0:0"
        } else {
            "[::]:0"
        }
        .parse()
        .map_err(|_| udp(io::Error::other("bad local address")))?;
        let socket = UdpSocket::bind(local).map_err(udp)?;
        socket.connect(peer).map_err(udp)?;
        socket.set_read_timeout(Some(timeout)).map_err(udp)?;
        Ok(UdpLink { socket, peer })
    }
}

impl Link for UdpLink {
    fn recv(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self.socket.recv(buf) {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(0)
            }
            // A previous send to a closed port surfaces here; the peer may come back.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self.socket.send(bytes) {
            Ok(_) => Ok(()),
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(e),
        }
    }

    fn describe(&self) -> String {
        format!("udp:{}", self.peer)
    }
}
