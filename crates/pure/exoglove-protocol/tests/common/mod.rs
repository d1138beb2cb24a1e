//! Proptest strategies for every frame kind.
#![allow(dead_code)]

use std::num::{NonZeroU16, NonZeroU32};

use exoglove_protocol::{
    Ack, AckResult, Actuate, ArrayString, ArrayVec, ChannelCounts, ChannelMask, Command,
    CommandBody, CommandKind, DeviceInfo, FirmwareVersion, Frame, FrameKind, MAX_ANGLE_CHANNELS,
    MAX_FORCE_CHANNELS, MAX_MUSCLE_CHANNELS, MAX_PRESSURE_CHANNELS, Pressure, Sample, StatusFlags,
    encode,
};
use proptest::collection::vec;
use proptest::prelude::*;

pub fn pressure() -> impl Strategy<Value = Pressure> {
    any::<u16>().prop_map(Pressure::from_deci_kpa)
}

pub fn mask() -> impl Strategy<Value = ChannelMask> {
    any::<u32>().prop_map(ChannelMask::from_bits)
}

fn bounded<T: std::fmt::Debug, const N: usize>(
    s: impl Strategy<Value = T>,
) -> impl Strategy<Value = ArrayVec<T, N>> {
    vec(s, 0..=N).prop_map(|v| v.into_iter().collect())
}

pub fn sample() -> impl Strategy<Value = Sample> {
    (
        (
            any::<u32>(),
            any::<u64>(),
            any::<u32>(),
            any::<u16>(),
            mask(),
            mask(),
        ),
        bounded::<u16, MAX_ANGLE_CHANNELS>(any::<u16>()),
        bounded::<i32, MAX_FORCE_CHANNELS>(any::<i32>()),
        bounded::<Pressure, MAX_PRESSURE_CHANNELS>(pressure()),
    )
        .prop_map(
            |((seq, device_time_us, ack_seq, status, brakes, angle_faults), a, f, p)| Sample {
                seq,
                device_time_us,
                ack_seq,
                status: StatusFlags::from_bits_retain(status),
                brakes,
                angle_faults,
                angle_counts: a,
                force_counts: f,
                pressures: p,
            },
        )
}

pub fn command_body() -> impl Strategy<Value = CommandBody> {
    prop_oneof![
        Just(CommandBody::Identify),
        (mask(), bounded::<Pressure, MAX_MUSCLE_CHANNELS>(pressure()))
            .prop_map(|(brakes, pressures)| CommandBody::Actuate(Actuate { brakes, pressures })),
        Just(CommandBody::Heartbeat),
        Just(CommandBody::Stop),
        (1..=u16::MAX).prop_map(|t| CommandBody::SetWatchdog {
            timeout_ms: NonZeroU16::new(t).unwrap()
        }),
        (1..=u32::MAX).prop_map(|r| CommandBody::SetSampleRate {
            rate_hz: NonZeroU32::new(r).unwrap()
        }),
        Just(CommandBody::StartStreaming),
        Just(CommandBody::StopStreaming),
        Just(CommandBody::Rearm),
    ]
}

pub fn command() -> impl Strategy<Value = Command> {
    (any::<u32>(), command_body()).prop_map(|(seq, body)| Command { seq, body })
}

pub fn model() -> impl Strategy<Value = ArrayString<32>> {
    prop_oneof!["[a-z0-9-]{0,32}", "\\PC{0,8}"].prop_map(|s: String| {
        // Up to 8 chars of at most 4 bytes each: always fits 32 bytes.
        ArrayString::from(&s).unwrap()
    })
}

pub fn device_info() -> impl Strategy<Value = DeviceInfo> {
    (
        (
            any::<u32>(),
            any::<u64>(),
            any::<(u8, u8, u16)>(),
            any::<u8>(),
        ),
        (
            0..=32usize,
            0..=16usize,
            0..=32usize,
            0..=16usize,
            0..=16usize,
        ),
        (any::<u32>(), any::<u32>(), 1..=u16::MAX, pressure()),
        model(),
    )
        .prop_map(
            |(
                (ack_seq, device_id, (major, minor, patch), protocol_version),
                (a, m, b, f, p),
                (max_sample_rate_hz, sample_rate_hz, wd, max_pressure),
                model,
            )| DeviceInfo {
                ack_seq,
                device_id,
                firmware: FirmwareVersion {
                    major,
                    minor,
                    patch,
                },
                protocol_version,
                channels: ChannelCounts::new(a, m, b, f, p).unwrap(),
                max_sample_rate_hz,
                sample_rate_hz,
                watchdog_timeout_ms: NonZeroU16::new(wd).unwrap(),
                max_pressure,
                model,
            },
        )
}

pub fn ack() -> impl Strategy<Value = Ack> {
    let commands: Vec<CommandKind> = FrameKind::ALL
        .iter()
        .filter_map(|k| CommandKind::new(*k))
        .collect();
    (
        any::<u32>(),
        proptest::sample::select(commands),
        proptest::sample::select(vec![
            AckResult::Accepted,
            AckResult::OutOfRange,
            AckResult::ChannelCount,
            AckResult::Unsupported,
            AckResult::Refused,
        ]),
    )
        .prop_map(|(seq, command, result)| Ack {
            seq,
            command,
            result,
        })
}

pub fn frame() -> impl Strategy<Value = Frame> {
    prop_oneof![
        4 => sample().prop_map(Frame::Sample),
        3 => command().prop_map(Frame::Command),
        1 => device_info().prop_map(Frame::DeviceInfo),
        1 => ack().prop_map(Frame::Ack),
    ]
}

pub fn encoded(frame: &Frame) -> Vec<u8> {
    let mut out = Vec::new();
    encode(frame, &mut out);
    out
}
