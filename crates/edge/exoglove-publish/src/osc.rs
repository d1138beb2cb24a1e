//! OSC over UDP: one bundle per sample (the address space is in the
//! [crate docs](crate#osc-address-space)). Encoding is the `rosc` crate's.

use crate::skeleton::{SkeletonMsg, osc_address};
use crate::{Hand, HelloMsg, PublishError, Publisher, SampleMsg, StatusMsg};
use exoglove_skeleton::XrJoint;
use rosc::{OscBundle, OscMessage, OscPacket, OscTime, OscType};
use std::collections::HashMap;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, UNIX_EPOCH};

const NAME: &str = "osc";

/// The OSC addresses of one joint, built once per joint name.
#[derive(Debug, Clone)]
struct JointAddrs {
    theta: String,
    alpha: String,
    ok: String,
}

impl JointAddrs {
    fn of(joint: &str) -> JointAddrs {
        let path = joint.replace('.', "/");
        JointAddrs {
            theta: format!("/exoglove/{path}"),
            alpha: format!("/exoglove/{path}/alpha"),
            ok: format!("/exoglove/{path}/ok"),
        }
    }
}

/// Sends every sample as one OSC bundle to a UDP target.
#[derive(Debug)]
pub struct OscPublisher {
    socket: UdpSocket,
    target: SocketAddr,
    addrs: HashMap<String, JointAddrs>,
    /// `/exoglove/skeleton/<joint>`, by `XrHandJointEXT` index.
    skeleton_addrs: Vec<String>,
    /// The hand in `skeleton_addrs`, once a two-glove run's samples showed one.
    skeleton_prefix: Option<String>,
    /// The glove's hand in a two-glove run ([`Publisher::start`]): in every
    /// address.
    hand: Option<Hand>,
    /// `/exoglove/frame` (`/exoglove/<hand>/frame`).
    frame_addr: String,
    /// `/exoglove/force/` (`/exoglove/<hand>/force/`), before the channel.
    force_addr: String,
    buf: Vec<u8>,
}

impl OscPublisher {
    /// A publisher sending to `target` (`HOST:PORT`; the first address it
    /// resolves to). The local socket binds an ephemeral port of the same
    /// address family. The socket is not connected, so a target that is not
    /// listening is not an error (UDP has no receiver to refuse).
    pub fn new(target: &str) -> Result<OscPublisher, PublishError> {
        let (socket, target) = udp_to(NAME, target)?;
        Ok(OscPublisher {
            socket,
            target,
            addrs: HashMap::new(),
            skeleton_addrs: XrJoint::ALL.iter().map(|j| osc_address(None, *j)).collect(),
            skeleton_prefix: None,
            hand: None,
            frame_addr: address(None, "frame"),
            force_addr: address(None, "force/"),
            buf: Vec::with_capacity(1024),
        })
    }

    /// Names `hand` in every address from now on (a glove of two;
    /// [`Publisher::start`] calls it): `/exoglove/<hand>/frame`,
    /// `/exoglove/<hand>/force/<channel>`, `/exoglove/<hand>/hello`,
    /// `/exoglove/<hand>/status`, `/exoglove/<hand>/skeleton/<joint>`. The
    /// joints' addresses follow their names (`left.index.pip` ->
    /// `/exoglove/left/index/pip`).
    pub fn set_hand(&mut self, hand: Option<Hand>) {
        self.hand = hand;
        self.frame_addr = address(hand, "frame");
        self.force_addr = address(hand, "force/");
        let prefix = hand.map(Hand::as_str);
        self.skeleton_addrs = XrJoint::ALL
            .iter()
            .map(|j| osc_address(prefix, *j))
            .collect();
        self.skeleton_prefix = prefix.map(str::to_owned);
    }

    /// Where the bundles go.
    pub fn target(&self) -> SocketAddr {
        self.target
    }

    /// The bundle for `sample` (what [`Publisher::publish`] sends).
    pub fn bundle(&mut self, sample: &SampleMsg) -> OscPacket {
        let mut content = Vec::with_capacity(1 + 3 * sample.joints.len() + sample.forces_n.len());
        content.push(message(
            self.frame_addr.clone(),
            vec![
                OscType::Long(i64::from(sample.seq)),
                OscType::Long(i64::try_from(sample.device_time_us).unwrap_or(i64::MAX)),
                OscType::Long(i64::try_from(sample.capture_ns).unwrap_or(i64::MAX)),
                OscType::Long(i64::from(sample.session)),
            ],
        ));
        for (name, value) in &sample.joints {
            let addrs = self
                .addrs
                .entry(name.clone())
                .or_insert_with(|| JointAddrs::of(name));
            // OSC floats are 32-bit: the narrowing is the format's.
            #[allow(clippy::cast_possible_truncation)]
            if value.ok {
                content.push(message(
                    addrs.theta.clone(),
                    vec![OscType::Float(value.theta_rad as f32)],
                ));
            }
            #[allow(clippy::cast_possible_truncation)]
            content.push(message(
                addrs.alpha.clone(),
                vec![OscType::Float(value.alpha_rad as f32)],
            ));
            content.push(message(addrs.ok.clone(), vec![OscType::Bool(value.ok)]));
        }
        for (i, f) in sample.forces_n.iter().enumerate() {
            #[allow(clippy::cast_possible_truncation)]
            content.push(message(
                format!("{}{i}", self.force_addr),
                vec![OscType::Float(*f as f32)],
            ));
        }
        OscPacket::Bundle(OscBundle {
            timetag: time_tag(sample.capture_ns),
            content,
        })
    }
}

impl OscPublisher {
    /// The bundle for `sample` with its skeleton: [`OscPublisher::bundle`]
    /// plus `/exoglove/skeleton/<joint>` `ffffffff` and `T`/`F` (position
    /// x, y, z in metres, quaternion x, y, z, w, radius in metres, measured)
    /// for each of the 26 joints (`/exoglove/<hand>/skeleton/<joint>` when
    /// the sample's joints are named `<hand>.finger.joint`, two gloves in one
    /// run).
    pub fn bundle_with_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
    ) -> OscPacket {
        let mut packet = self.bundle(sample);
        // Two gloves in one run name their joints `left.index.pip`: the
        // skeleton's addresses then carry the hand too.
        let hand = skeleton.handedness.as_str();
        let prefixed = sample
            .joints
            .keys()
            .next()
            .is_some_and(|k| k.strip_prefix(hand).is_some_and(|r| r.starts_with('.')));
        if prefixed && self.skeleton_prefix.as_deref() != Some(hand) {
            self.skeleton_addrs = XrJoint::ALL
                .iter()
                .map(|j| osc_address(Some(hand), *j))
                .collect();
            self.skeleton_prefix = Some(hand.to_owned());
        }
        if let OscPacket::Bundle(b) = &mut packet {
            for (addr, j) in self.skeleton_addrs.iter().zip(&skeleton.joints) {
                let mut args = Vec::with_capacity(9);
                // OSC floats are 32-bit: the narrowing is the format's.
                #[allow(clippy::cast_possible_truncation)]
                for v in j
                    .position_m
                    .iter()
                    .chain(&j.orientation_xyzw)
                    .chain(std::iter::once(&j.radius_m))
                {
                    args.push(OscType::Float(*v as f32));
                }
                args.push(OscType::Bool(j.measured));
                b.content.push(message(addr.clone(), args));
            }
        }
        packet
    }

    fn send_packet(&mut self, packet: &OscPacket) -> Result<(), PublishError> {
        self.buf.clear();
        rosc::encoder::encode_into(packet, &mut self.buf).map_err(|e| PublishError::Other {
            publisher: NAME.to_owned(),
            message: format!("OSC encoding failed: {e}"),
        })?;
        send(&self.socket, &self.buf, self.target, NAME)
    }
}

/// `/exoglove/<rest>`, or `/exoglove/<hand>/<rest>` for a glove of two.
fn address(hand: Option<Hand>, rest: &str) -> String {
    match hand {
        Some(h) => format!("/exoglove/{h}/{rest}"),
        None => format!("/exoglove/{rest}"),
    }
}

/// `/exoglove/hello` (see the [crate docs](crate#osc-address-space)).
pub fn hello_message(hello: &HelloMsg) -> OscPacket {
    hello_message_for(hello, None)
}

/// `/exoglove/hello`, or `/exoglove/<hand>/hello` for a glove of two.
pub fn hello_message_for(hello: &HelloMsg, hand: Option<Hand>) -> OscPacket {
    let s = |v: &Option<String>| OscType::String(v.clone().unwrap_or_default());
    let handedness = hello.handedness.map_or("", Hand::as_str);
    message(
        address(hand, "hello"),
        vec![
            OscType::Int(i32::try_from(hello.schema_version).unwrap_or(i32::MAX)),
            OscType::String(hello.software_version.clone()),
            s(&hello.device_id),
            s(&hello.firmware),
            OscType::String(handedness.to_owned()),
        ],
    )
}

/// `/exoglove/status` (see the [crate docs](crate#osc-address-space)).
pub fn status_message(status: &StatusMsg) -> OscPacket {
    status_message_for(status, None)
}

/// `/exoglove/status`, or `/exoglove/<hand>/status` for a glove of two.
pub fn status_message_for(status: &StatusMsg, hand: Option<Hand>) -> OscPacket {
    let long = |v: u64| OscType::Long(i64::try_from(v).unwrap_or(i64::MAX));
    // OSC floats are 32-bit: the narrowing is the format's.
    #[allow(clippy::cast_possible_truncation)]
    let args = vec![
        OscType::Bool(status.connected),
        OscType::Float(status.rate_hz as f32),
        OscType::Float(status.latency_p99_us as f32),
        long(status.drops),
        long(status.corrupt_frames),
        long(status.reconnects),
        long(status.watchdog_trips),
        OscType::Bool(status.stop_latched),
    ];
    message(address(hand, "status"), args)
}

fn message(addr: String, args: Vec<OscType>) -> OscPacket {
    OscPacket::Message(OscMessage { addr, args })
}

/// The NTP time tag of `ns` since the Unix epoch; "immediately" (0, 1) if
/// it cannot be represented (before 1900 or after 2036).
fn time_tag(ns: u64) -> OscTime {
    OscTime::try_from(UNIX_EPOCH + Duration::from_nanos(ns)).unwrap_or(OscTime {
        seconds: 0,
        fractional: 1,
    })
}

impl Publisher for OscPublisher {
    fn name(&self) -> &str {
        NAME
    }

    fn publish(&mut self, sample: &SampleMsg, _json: &str) -> Result<(), PublishError> {
        let packet = self.bundle(sample);
        self.send_packet(&packet)
    }

    fn publish_skeleton(
        &mut self,
        sample: &SampleMsg,
        skeleton: &SkeletonMsg,
        _json: &str,
    ) -> Result<(), PublishError> {
        let packet = self.bundle_with_skeleton(sample, skeleton);
        self.send_packet(&packet)
    }

    fn start(&mut self, hand: Option<Hand>) {
        self.set_hand(hand);
    }

    fn hello(&mut self, hello: &HelloMsg, _json: &str) -> Result<(), PublishError> {
        self.send_packet(&hello_message_for(hello, self.hand))
    }

    fn status(&mut self, status: &StatusMsg, _json: &str) -> Result<(), PublishError> {
        self.send_packet(&status_message_for(status, self.hand))
    }
}

/// A UDP socket for sending to `target` (`HOST:PORT`), bound to an
/// ephemeral port of the target's address family.
pub(crate) fn udp_to(
    publisher: &str,
    target: &str,
) -> Result<(UdpSocket, SocketAddr), PublishError> {
    let addr = target
        .to_socket_addrs()
        .map_err(|e| PublishError::Other {
            publisher: publisher.to_owned(),
            message: format!("cannot resolve target {target:?} (want HOST:PORT): {e}"),
        })?
        .next()
        .ok_or_else(|| PublishError::Other {
            publisher: publisher.to_owned(),
            message: format!("target {target:?} resolves to no address"),
        })?;
    let local: SocketAddr = if addr.is_ipv4() {
        ([0, 0, 0, 0], 0).into()
    } else {
        (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
    };
    let socket = UdpSocket::bind(local).map_err(|e| PublishError::io(publisher, e))?;
    Ok((socket, addr))
}

/// Sends one datagram. Errors a datagram-based send can report transiently
/// (a full buffer, an ICMP refusal from an earlier send) are not failures of
/// the publisher: UDP is lossy by contract and the pipeline must go on.
pub(crate) fn send(
    socket: &UdpSocket,
    buf: &[u8],
    target: SocketAddr,
    publisher: &str,
) -> Result<(), PublishError> {
    match socket.send_to(buf, target) {
        Ok(_) => Ok(()),
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::ConnectionRefused | std::io::ErrorKind::WouldBlock
            ) =>
        {
            Ok(())
        }
        Err(e) => Err(PublishError::io(publisher, e)),
    }
}
