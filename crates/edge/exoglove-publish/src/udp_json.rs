//! JSON lines over UDP (`--udp-out HOST:PORT`): every message is one line of
//! tagged JSON (`{"type":"sample",...}`) ending in `\n`, one line per
//! datagram, so `nc -ul PORT` prints one message a line and a receiver never
//! has to reassemble.

use crate::osc::{send, udp_to};
use crate::{HelloMsg, PublishError, Publisher, SampleMsg, StatusMsg};
use std::net::{SocketAddr, UdpSocket};

const NAME: &str = "udp-json";

/// Sends every message as one JSON line in one UDP datagram.
#[derive(Debug)]
pub struct UdpJsonPublisher {
    socket: UdpSocket,
    target: SocketAddr,
    buf: Vec<u8>,
}

impl UdpJsonPublisher {
    /// A publisher sending to `target` (`HOST:PORT`). As for OSC, the socket
    /// is not connected: nobody listening is not an error.
    pub fn new(target: &str) -> Result<UdpJsonPublisher, PublishError> {
        let (socket, target) = udp_to(NAME, target)?;
        Ok(UdpJsonPublisher {
            socket,
            target,
            buf: Vec::with_capacity(1024),
        })
    }

    /// Where the datagrams go.
    pub fn target(&self) -> SocketAddr {
        self.target
    }

    fn line(&mut self, json: &str) -> Result<(), PublishError> {
        self.buf.clear();
        self.buf.extend_from_slice(json.as_bytes());
        self.buf.push(b'\n');
        send(&self.socket, &self.buf, self.target, NAME)
    }
}

impl Publisher for UdpJsonPublisher {
    fn name(&self) -> &str {
        NAME
    }

    fn publish(&mut self, _sample: &SampleMsg, json: &str) -> Result<(), PublishError> {
        self.line(json)
    }

    fn hello(&mut self, _hello: &HelloMsg, json: &str) -> Result<(), PublishError> {
        self.line(json)
    }

    fn status(&mut self, _status: &StatusMsg, json: &str) -> Result<(), PublishError> {
        self.line(json)
    }
}
