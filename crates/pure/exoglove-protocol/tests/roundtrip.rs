//! Encode -> decode is the identity, for every frame kind, however the bytes are split.

mod common;

use common::encoded;
use exoglove_protocol::{DELIMITER, Decoder, Frame, MAX_ENCODED_LEN, encode_to_slice, encoded_len};
use proptest::prelude::*;

fn decode_all(bytes: &[u8]) -> Vec<Frame> {
    let mut dec = Decoder::new();
    let frames: Vec<Frame> = dec.push(bytes).map(|e| e.expect("clean stream")).collect();
    assert_eq!(dec.stats().bytes_skipped, 0);
    assert_eq!(dec.stats().frames_corrupt, 0);
    assert_eq!(dec.pending_len(), 0);
    frames
}

fn check_roundtrip(frame: &Frame) {
    let bytes = encoded(frame);
    // Shape: delimiter, COBS bytes free of zeros, delimiter.
    assert!(bytes.len() <= MAX_ENCODED_LEN);
    assert_eq!(bytes.len(), encoded_len(frame));
    assert_eq!(bytes[0], DELIMITER);
    assert_eq!(bytes[bytes.len() - 1], DELIMITER);
    assert!(bytes[1..bytes.len() - 1].iter().all(|&b| b != DELIMITER));
    // The slice API writes the same bytes and refuses a short buffer.
    let mut buf = [0u8; MAX_ENCODED_LEN];
    let n = encode_to_slice(frame, &mut buf).unwrap();
    assert_eq!(&buf[..n], &bytes[..]);
    assert!(encode_to_slice(frame, &mut buf[..n - 1]).is_err());
    // And it decodes to the frame it came from.
    assert_eq!(decode_all(&bytes), vec![frame.clone()]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn sample_roundtrip(s in common::sample()) {
        check_roundtrip(&Frame::Sample(s));
    }

    #[test]
    fn command_roundtrip(c in common::command()) {
        check_roundtrip(&Frame::Command(c));
    }

    #[test]
    fn device_info_roundtrip(d in common::device_info()) {
        check_roundtrip(&Frame::DeviceInfo(d));
    }

    #[test]
    fn ack_roundtrip(a in common::ack()) {
        check_roundtrip(&Frame::Ack(a));
    }

    /// A stream of frames, cut into arbitrary chunks, decodes to the same frames.
    #[test]
    fn stream_roundtrip_any_chunking(
        frames in proptest::collection::vec(common::frame(), 0..20),
        cuts in proptest::collection::vec(any::<prop::sample::Index>(), 0..12),
    ) {
        let line: Vec<u8> = frames.iter().flat_map(encoded).collect();
        let mut cut_at: Vec<usize> = cuts.iter().map(|i| i.index(line.len() + 1)).collect();
        cut_at.push(0);
        cut_at.push(line.len());
        cut_at.sort_unstable();
        let mut dec = Decoder::new();
        let mut got = Vec::new();
        for w in cut_at.windows(2) {
            for e in dec.push(&line[w[0]..w[1]]) {
                got.push(e.unwrap());
            }
        }
        prop_assert_eq!(got, frames.clone());
        prop_assert_eq!(dec.stats().frames_ok, frames.len() as u64);
        prop_assert_eq!(dec.stats().bytes_in, line.len() as u64);
        prop_assert_eq!(dec.stats().bytes_skipped, 0);
    }
}

/// Dropping the iterator early still consumes the bytes, and says so.
#[test]
fn dropped_iterator_counts_unread() {
    use exoglove_protocol::{Command, CommandBody};
    let frames: Vec<Frame> = (1..=3)
        .map(|seq| {
            Frame::Command(Command {
                seq,
                body: CommandBody::Heartbeat,
            })
        })
        .collect();
    let line: Vec<u8> = frames.iter().flat_map(encoded).collect();
    let mut dec = Decoder::new();
    let first = dec.push(&line).next();
    assert_eq!(first, Some(Ok(frames[0].clone())));
    assert_eq!(dec.stats().frames_ok, 3);
    assert_eq!(dec.stats().frames_unread, 2);
    assert_eq!(dec.pending_len(), 0);
}
