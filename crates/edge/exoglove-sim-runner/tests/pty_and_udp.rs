//! The simulated glove over a real pseudo-terminal and over UDP loopback,
//! read by the host session: handshake, streaming, decoded counts.

use exoglove_core::Angle;
use exoglove_device::{GloveSession, SerialLink, SessionConfig, UdpLink};
use exoglove_glove::{GloveDescription, HandModel, ReadingStatus};
use exoglove_sim::{NoiseModel, Script, SimDevice, VirtualHand};
use exoglove_sim_runner::{SimEndpoint, SimRunner};
use std::path::Path;
use std::time::{Duration, Instant};

fn sim_device() -> SimDevice {
    let d = GloveDescription::default_glove();
    let hand = VirtualHand::new(
        &d,
        |_| None,
        Script::Hold {
            theta: Angle::from_deg(40.0),
        },
        NoiseModel {
            sensor_sd: Angle::ZERO,
            placement_sd: Angle::ZERO,
            tremor: Angle::ZERO,
        },
        5,
    )
    .unwrap();
    SimDevice::new(hand, &d, 0xC0FFEE)
}

fn stream_for(session: &mut GloveSession, dur: Duration) -> Vec<exoglove_device::Captured> {
    let mut got = Vec::new();
    let t = Instant::now();
    while t.elapsed() < dur {
        session.poll(&mut got).unwrap();
    }
    got
}

fn check_stream(
    got: &[exoglove_device::Captured],
    truth_from: &SimDevice,
    rate_hz: f64,
    secs: f64,
) {
    let d = GloveDescription::default_glove();
    let hand = HandModel::with_geometry(&d, |n| truth_from.hand().truth(n)).unwrap();
    // How many arrive in `secs` of wall time depends on the machine's
    // load; that they are contiguous and one device period apart does not.
    if rate_hz > 0.0 {
        assert!(
            got.len() > 20,
            "only {} samples in {secs} s at {rate_hz} Hz",
            got.len()
        );
        #[allow(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            reason = "1e6 / rate_hz: a small whole number of us"
        )]
        let period_us = (1e6 / rate_hz).round() as u64;
        for w in got.windows(2) {
            assert_eq!(
                w[1].sample.device_time_us - w[0].sample.device_time_us,
                period_us
            );
        }
    }
    for w in got.windows(2) {
        assert_eq!(
            w[1].sample.seq,
            w[0].sample.seq.wrapping_add(1),
            "gap on a clean line"
        );
    }
    let mut readings = Vec::new();
    let counts: Vec<u32> = got[0]
        .sample
        .angle_counts
        .iter()
        .map(|&c| u32::from(c))
        .collect();
    hand.evaluate(&counts, &mut readings).unwrap();
    let pip = hand.joint_names().position(|n| n == "index.pip").unwrap();
    assert_eq!(readings[pip].status, ReadingStatus::Ok);
    assert!(
        (readings[pip].theta.deg() - 40.0).abs() < 0.1,
        "{}",
        readings[pip].theta.deg()
    );
}

#[test]
fn sim_on_a_pseudo_terminal_streams_to_the_host() {
    let sim = SimRunner::start(sim_device(), SimEndpoint::Pty { link: None }).unwrap();
    assert!(sim.address().starts_with("/dev/pts/"), "{}", sim.address());
    let link = SerialLink::open(Path::new(sim.address()), Duration::from_millis(20)).unwrap();
    let cfg = SessionConfig {
        rate_hz: 1000,
        need_angle_channels: 8,
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(Box::new(link), &cfg).unwrap();
    assert_eq!(session.info().device_id, 0xC0FFEE);
    let got = stream_for(&mut session, Duration::from_millis(500));
    check_stream(&got, &sim.device(), 1000.0, 0.5);
    assert_eq!(session.stats().corrupt_frames, 0);
    session.close();
    sim.stop().unwrap();
}

#[test]
fn sim_on_udp_streams_to_the_host() {
    let sim = SimRunner::start(
        sim_device(),
        SimEndpoint::Udp {
            bind: "127.0.0.1:0".parse().unwrap(),
        },
    )
    .unwrap();
    let link = UdpLink::connect(sim.address(), Duration::from_millis(20)).unwrap();
    let cfg = SessionConfig {
        rate_hz: 2000,
        need_angle_channels: 8,
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(Box::new(link), &cfg).unwrap();
    let got = stream_for(&mut session, Duration::from_millis(500));
    check_stream(&got, &sim.device(), 2000.0, 0.5);
    session.close();
}

#[test]
fn a_stray_udp_sender_can_neither_steal_the_stream_nor_command_the_glove_but_may_stop_it() {
    use exoglove_protocol::{Command, CommandBody, Frame, StatusFlags, encode};
    let sim = SimRunner::start(
        sim_device(),
        SimEndpoint::Udp {
            bind: "127.0.0.1:0".parse().unwrap(),
        },
    )
    .unwrap();
    let link = UdpLink::connect(sim.address(), Duration::from_millis(20)).unwrap();
    let cfg = SessionConfig {
        need_angle_channels: 8,
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(Box::new(link), &cfg).unwrap();
    let mut got = Vec::new();
    while got.len() < 100 {
        session.poll(&mut got).unwrap();
    }
    // 200 datagrams from another socket, each a valid command that would
    // end the host's stream.
    let stray = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    stray
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let mut frame = Vec::new();
    for seq in 0..200 {
        frame.clear();
        encode(
            &Frame::Command(Command {
                seq,
                body: if seq % 2 == 0 {
                    CommandBody::StopStreaming
                } else {
                    CommandBody::Identify
                },
            }),
            &mut frame,
        );
        stray.send_to(&frame, sim.address()).unwrap();
    }
    let before = got.len();
    while got.len() < before + 300 {
        session.poll(&mut got).unwrap();
    }
    assert_eq!(session.stats().lost, 0, "the stray sender cost samples");
    for w in got.windows(2) {
        assert_eq!(w[1].sample.seq, w[0].sample.seq.wrapping_add(1));
    }
    assert!(
        got.iter()
            .all(|c| !c.sample.status.contains(StatusFlags::STOP_LATCHED)),
        "latched without a Stop"
    );
    let mut buf = [0u8; 2048];
    assert!(
        stray.recv_from(&mut buf).is_err(),
        "the stray sender got data"
    );
    // But anyone may stop the glove: a stranger's Stop is obeyed and acked
    // to the stranger, and the host sees the latch.
    frame.clear();
    encode(
        &Frame::Command(Command {
            seq: 1000,
            body: CommandBody::Stop,
        }),
        &mut frame,
    );
    stray.send_to(&frame, sim.address()).unwrap();
    stray
        .set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let n = stray.recv_from(&mut buf).unwrap().0;
    let acks: Vec<_> = exoglove_protocol::Decoder::new()
        .push(&buf[..n])
        .flatten()
        .collect();
    assert!(
        matches!(&acks[..], [Frame::Ack(a)] if a.seq == 1000 && a.command.kind() == exoglove_protocol::FrameKind::Stop),
        "{acks:?}"
    );
    let t = Instant::now();
    loop {
        let from = got.len();
        session.poll(&mut got).unwrap();
        if got[from..]
            .iter()
            .any(|c| c.sample.status.contains(StatusFlags::STOP_LATCHED))
        {
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "the Stop did not latch"
        );
    }
    session.close();
    // Once the host has gone quiet, a new host can take the port.
    std::thread::sleep(exoglove_sim_runner::UDP_PEER_IDLE + Duration::from_millis(200));
    let link = UdpLink::connect(sim.address(), Duration::from_millis(20)).unwrap();
    let mut session = GloveSession::open(Box::new(link), &cfg).unwrap();
    let mut got = Vec::new();
    while got.len() < 10 {
        session.poll(&mut got).unwrap();
    }
    session.close();
}

#[test]
fn a_silent_port_fails_the_handshake_with_a_clear_error() {
    // A UDP port nobody answers on.
    let quiet = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = quiet.local_addr().unwrap().to_string();
    let link = UdpLink::connect(&addr, Duration::from_millis(20)).unwrap();
    let cfg = SessionConfig {
        handshake_timeout: Duration::from_millis(300),
        ..SessionConfig::default()
    };
    let err = GloveSession::open(Box::new(link), &cfg)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("handshake") && err.contains(&addr), "{err}");
}

#[test]
fn corrupted_and_dropped_bytes_are_counted_and_never_decoded_into_angles() {
    use exoglove_sim_runner::LineFaults;
    let faults = LineFaults {
        corrupt_probability: 2e-3,
        drop_probability: 1e-3,
        seed: 9,
    };
    let sim = SimRunner::start_with_faults(sim_device(), SimEndpoint::Pty { link: None }, faults)
        .unwrap();
    let link = SerialLink::open(Path::new(sim.address()), Duration::from_millis(20)).unwrap();
    let cfg = SessionConfig {
        rate_hz: 2000,
        need_angle_channels: 8,
        ..SessionConfig::default()
    };
    // The handshake itself may need a retry on a noisy line.
    let mut session = GloveSession::open(Box::new(link), &cfg).unwrap();
    // Until 1000 good samples, however long a loaded machine takes.
    let mut got = Vec::new();
    while got.len() < 1000 {
        session.poll(&mut got).unwrap();
    }
    let stats = session.stats();
    // About 82 bytes per frame at 3e-3 damage per byte: a quarter of the frames are hit.
    assert!(stats.corrupt_frames > 50, "{stats:?}");
    assert!(stats.lost > 50, "{stats:?}");
    // Every sample that got through carries exactly what the glove sent: the
    // hand holds still (no noise), so every count is the same as the first.
    let first = got[0].sample.angle_counts.clone();
    for c in &got {
        assert_eq!(
            c.sample.angle_counts, first,
            "a damaged frame was decoded (seq {})",
            c.sample.seq
        );
        assert_eq!(c.sample.angle_counts.len(), 8);
    }
    // And the decoded angles are the true ones.
    check_stream(&got[..1], &sim.device(), 0.0, 0.0);
}

/// Regression: the runner kept trying to flush its transmit FIFO into a
/// pseudo-terminal nobody read any more, in a blocking write, and stopping
/// it (its `Drop`) joined that thread forever: `exoglove run` hung on its
/// way out of an error after the startup calibration.
#[test]
fn stopping_a_simulator_whose_host_stopped_reading_does_not_hang() {
    let sim = SimRunner::start(sim_device(), SimEndpoint::Pty { link: None }).unwrap();
    let link = SerialLink::open(Path::new(sim.address()), Duration::from_millis(20)).unwrap();
    let cfg = SessionConfig {
        rate_hz: 1000,
        need_angle_channels: 8,
        ..SessionConfig::default()
    };
    let mut session = GloveSession::open(Box::new(link), &cfg).unwrap();
    assert!(!stream_for(&mut session, Duration::from_millis(100)).is_empty());
    // The host stops reading while the glove streams: the line and the
    // glove's FIFO fill. Then it reads a little (room on the line: the
    // runner's next write of its whole FIFO starts, and blocks once the room
    // is used up) and goes away.
    std::thread::sleep(Duration::from_millis(400));
    let mut got = Vec::new();
    let _ = session.poll(&mut got);
    std::thread::sleep(Duration::from_millis(50));
    drop(session);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let r = sim.stop();
        let _ = tx.send(r.is_ok());
    });
    let stopped = rx.recv_timeout(Duration::from_secs(10));
    assert_eq!(stopped, Ok(true), "the simulator did not stop");
}
