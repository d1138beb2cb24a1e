//! Test vectors: fixed frames and their exact bytes on the line, as listed in
//! `docs/protocol.md` for firmware authors. A change here is a wire-format change.

use std::num::NonZeroU16;

use exoglove_protocol::{
    Ack, AckResult, Actuate, ArrayString, ChannelCounts, ChannelMask, Command, CommandBody,
    CommandKind, Decoder, DeviceInfo, FirmwareVersion, Frame, FrameKind, Pressure, Sample,
    StatusFlags, encode,
};

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn vectors() -> Vec<(&'static str, Frame)> {
    let heartbeat = Frame::Command(Command {
        seq: 1,
        body: CommandBody::Heartbeat,
    });
    let mut act = Actuate {
        brakes: ChannelMask::from_channels([0, 2]).unwrap(),
        ..Actuate::default()
    };
    act.pressures.extend([
        Pressure::from_kpa(150.0).unwrap(),
        Pressure::ZERO,
        Pressure::from_kpa(80.5).unwrap(),
    ]);
    let actuate = Frame::Command(Command {
        seq: 2,
        body: CommandBody::Actuate(act),
    });
    let mut s = Sample {
        seq: 41,
        device_time_us: 4100,
        ack_seq: 2,
        status: StatusFlags::STREAMING,
        brakes: ChannelMask::from_channels([0, 2]).unwrap(),
        angle_faults: ChannelMask::EMPTY,
        ..Sample::default()
    };
    s.angle_counts.extend([2048, 1900, 3000]);
    s.force_counts.extend([1200, -35]);
    s.pressures.extend([Pressure::from_kpa(149.8).unwrap()]);
    let sample = Frame::Sample(s);
    let info = Frame::DeviceInfo(DeviceInfo {
        ack_seq: 3,
        device_id: 0x0123_4567_89ab_cdef,
        firmware: FirmwareVersion {
            major: 1,
            minor: 2,
            patch: 3,
        },
        protocol_version: 2,
        channels: ChannelCounts::new(8, 8, 8, 3, 8).unwrap(),
        max_sample_rate_hz: 10_000,
        sample_rate_hz: 1000,
        watchdog_timeout_ms: NonZeroU16::new(50).unwrap(),
        max_pressure: Pressure::from_kpa(400.0).unwrap(),
        model: ArrayString::from("exoglove-sim").unwrap(),
    });
    let ack = Frame::Ack(Ack {
        seq: 4,
        command: CommandKind::new(FrameKind::SetSampleRate).unwrap(),
        result: AckResult::OutOfRange,
    });
    let stop = Frame::Command(Command {
        seq: 5,
        body: CommandBody::Stop,
    });
    let rearm = Frame::Command(Command {
        seq: 6,
        body: CommandBody::Rearm,
    });
    let latched = Frame::Sample(Sample {
        seq: 42,
        device_time_us: 5100,
        ack_seq: 5,
        status: StatusFlags::STREAMING | StatusFlags::VENTED | StatusFlags::STOP_LATCHED,
        ..Sample::default()
    });
    vec![
        ("heartbeat", heartbeat),
        ("actuate", actuate),
        ("sample", sample),
        ("device_info", info),
        ("ack", ack),
        ("stop", stop),
        ("rearm", rearm),
        ("sample_latched", latched),
    ]
}

/// Checked against an independent Python implementation of CRC-32C and COBS
/// (the reference snippet in `docs/protocol.md`).
const EXPECTED: [(&str, &str); 8] = [
    ("heartbeat", "00 04 02 03 01 01 01 05 05 c6 d0 19 00"),
    (
        "actuate",
        "00 04 02 02 02 01 01 02 05 01 01 04 03 dc 05 01 07 25 03 0d f7 f2 db 00",
    ),
    (
        "sample",
        "00 04 02 81 29 01 01 03 04 10 01 01 01 01 01 02 02 01 01 02 01 02 05 01 01 01 01 01 01 02 03 09 08 6c 07 b8 0b 02 b0 04 01 0c dd ff ff ff 01 da 05 c5 bc 25 6a 00",
    ),
    (
        "device_info",
        "00 04 02 82 03 01 01 0c ef cd ab 89 67 45 23 01 01 02 03 09 02 08 08 08 03 08 10 27 01 03 e8 03 01 02 32 14 a0 0f 0c 65 78 6f 67 6c 6f 76 65 2d 73 69 6d 32 a7 3c f6 00",
    ),
    ("ack", "00 04 02 83 04 01 01 07 06 01 2e d6 6a 7a 00"),
    ("stop", "00 04 02 04 05 01 01 05 b2 f9 84 ca 00"),
    ("rearm", "00 04 02 09 06 01 01 05 06 aa 95 b5 00"),
    (
        "sample_latched",
        "00 04 02 81 2a 01 01 03 ec 13 01 01 01 01 01 02 05 01 01 03 05 02 01 01 01 01 01 01 01 01 01 01 05 d7 3e e3 cb 00",
    ),
];

#[test]
fn test_vectors() {
    for ((name, frame), (ename, expected)) in vectors().into_iter().zip(EXPECTED) {
        assert_eq!(name, ename);
        let mut bytes = Vec::new();
        encode(&frame, &mut bytes);
        assert_eq!(hex(&bytes), expected, "{name}");
        let got: Vec<_> = Decoder::new().push(&bytes).collect();
        assert_eq!(got, vec![Ok(frame)]);
    }
}

/// The sizes quoted in `docs/protocol.md` section 10.
#[test]
fn documented_sizes() {
    use exoglove_protocol::{MAX_ENCODED_LEN, encoded_len};
    let sample = |pressures: usize| {
        let mut s = Sample::default();
        s.angle_counts.extend([0; 8]);
        s.force_counts.extend([0; 3]);
        s.pressures
            .extend(std::iter::repeat_n(Pressure::ZERO, pressures));
        Frame::Sample(s)
    };
    assert_eq!(encoded_len(&sample(8)), 82);
    assert_eq!(encoded_len(&sample(0)), 66);
    let mut a = Actuate::default();
    a.pressures.extend([Pressure::ZERO; 8]);
    let actuate = Frame::Command(Command {
        seq: 1,
        body: CommandBody::Actuate(a),
    });
    assert_eq!(encoded_len(&actuate), 34);
    let hb = Frame::Command(Command {
        seq: 1,
        body: CommandBody::Heartbeat,
    });
    assert_eq!(encoded_len(&hb), 13);
    assert_eq!(MAX_ENCODED_LEN, 198);
}
