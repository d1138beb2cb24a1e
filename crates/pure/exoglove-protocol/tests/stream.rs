//! Hostile byte streams: never a panic, garbage is skipped, damage is detected.

mod common;

use common::encoded;
use exoglove_protocol::{DecodeError, Decoder, Frame, MAX_COBS_LEN};
use proptest::prelude::*;

/// Push `bytes` in chunks; return the good frames and the decoder.
fn decode_chunked(bytes: &[u8], chunk: usize) -> (Vec<Frame>, Vec<DecodeError>, Decoder) {
    let mut dec = Decoder::new();
    let mut ok = Vec::new();
    let mut err = Vec::new();
    for c in bytes.chunks(chunk.max(1)) {
        for e in dec.push(c) {
            match e {
                Ok(f) => ok.push(f),
                Err(e) => err.push(e),
            }
        }
        assert!(dec.pending_len() <= MAX_COBS_LEN);
    }
    (ok, err, dec)
}

/// Bytes biased towards delimiters and COBS-looking runs.
fn noisy_bytes() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(
        prop_oneof![3 => any::<u8>(), 1 => Just(0u8), 1 => 1u8..8],
        0..2048,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Any byte stream, in any chunking: no panic, bounded memory, sane counters.
    #[test]
    fn any_bytes_never_panic(bytes in noisy_bytes(), chunk in 1usize..300) {
        let (ok, err, dec) = decode_chunked(&bytes, chunk);
        let s = dec.stats();
        prop_assert_eq!(s.bytes_in, bytes.len() as u64);
        prop_assert!(s.bytes_skipped <= s.bytes_in);
        prop_assert_eq!(s.frames_ok, ok.len() as u64);
        prop_assert_eq!(s.frames_corrupt + s.frames_rejected, err.len() as u64);
    }

    /// Valid frames with random bytes overwritten, inserted and deleted: no
    /// panic, and whatever decodes is one of the frames that were sent.
    #[test]
    fn mangled_streams_never_misdecode(
        frames in proptest::collection::vec(common::frame(), 1..8),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..16),
        chunk in 1usize..200,
    ) {
        let mut line: Vec<u8> = frames.iter().flat_map(encoded).collect();
        for (at, byte, op) in edits {
            let i = at.index(line.len());
            match op {
                0 => line[i] ^= byte | 1,
                1 => line.insert(i, byte),
                _ => { line.remove(i); }
            }
            if line.is_empty() { break; }
        }
        let (ok, _, _) = decode_chunked(&line, chunk);
        for f in &ok {
            prop_assert!(frames.contains(f), "mis-decoded {:?}", f);
        }
    }

    /// Garbage before, between and after frames costs nothing: every frame decodes.
    #[test]
    fn garbage_between_frames_is_skipped(
        frames in proptest::collection::vec(common::frame(), 1..10),
        garbage in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..300), 11),
        chunk in 1usize..400,
    ) {
        let mut line = garbage[0].clone();
        for (f, g) in frames.iter().zip(&garbage[1..]) {
            line.extend(encoded(f));
            line.extend(g);
        }
        let (ok, _, dec) = decode_chunked(&line, chunk);
        prop_assert_eq!(&ok, &frames);
        let garbage_len: usize = garbage[..=frames.len()].iter().map(Vec::len).sum();
        // Skipped bytes: the garbage, and no more than one delimiter per run of it.
        prop_assert!(dec.stats().bytes_skipped <= (garbage_len + frames.len() + 1) as u64);
    }

    /// Garbage inside a frame loses that frame only.
    #[test]
    fn garbage_inside_a_frame_loses_only_it(
        frames in proptest::collection::vec(common::frame(), 1..6),
        victim in any::<prop::sample::Index>(),
        at in any::<prop::sample::Index>(),
        garbage in proptest::collection::vec(any::<u8>(), 1..64),
    ) {
        let victim = victim.index(frames.len());
        let mut line = Vec::new();
        for (i, f) in frames.iter().enumerate() {
            let mut bytes = encoded(f);
            if i == victim {
                // Between two COBS bytes. (Zeros inserted right after the
                // leading or before the trailing delimiter are only idle
                // delimiters and rightly harmless.)
                let pos = 2 + at.index(bytes.len() - 3);
                bytes.splice(pos..pos, garbage.iter().copied());
            }
            line.extend(bytes);
        }
        let (ok, err, _) = decode_chunked(&line, line.len());
        let mut expected = frames.clone();
        expected.remove(victim);
        prop_assert_eq!(ok, expected);
        prop_assert!(!err.is_empty());
    }

}

proptest! {
    // Each case decodes ~1600 damaged streams (every bit of the frame).
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Flip any single bit of a frame's line encoding (delimiters included):
    /// the frame is never decoded, into itself or anything else, and its
    /// neighbours still are.
    #[test]
    fn every_single_bit_flip_is_detected(
        prev in common::frame(),
        frame in common::frame(),
        next in common::frame(),
    ) {
        let p = encoded(&prev);
        let f = encoded(&frame);
        let n = encoded(&next);
        for bit in 0..f.len() * 8 {
            let mut line = p.clone();
            let mut damaged = f.clone();
            damaged[bit / 8] ^= 1 << (bit % 8);
            line.extend(&damaged);
            line.extend(&n);
            let (ok, err, dec) = decode_chunked(&line, line.len());
            prop_assert_eq!(&ok, &vec![prev.clone(), next.clone()], "bit {}", bit);
            prop_assert!(!err.is_empty());
            prop_assert!(dec.stats().frames_corrupt >= 1);
        }
    }
}

/// A run without delimiters longer than any frame is reported once, skipped,
/// and the decoder holds no more than one frame's bytes meanwhile.
#[test]
fn oversized_run_is_skipped_with_bounded_memory() {
    use exoglove_protocol::{Command, CommandBody};
    let hb = Frame::Command(Command {
        seq: 9,
        body: CommandBody::Heartbeat,
    });
    let mut line = vec![0x55u8; 100_000];
    line.extend(encoded(&hb));
    let (ok, err, dec) = decode_chunked(&line, 777);
    assert_eq!(ok, vec![hb]);
    assert_eq!(
        err,
        vec![DecodeError::Oversized {
            max_len: MAX_COBS_LEN
        }]
    );
    // The run and the delimiter that closes it.
    assert_eq!(dec.stats().bytes_skipped, 100_001);
    assert_eq!(dec.stats().frames_corrupt, 1);
}

/// An intact frame of another protocol version or an unknown kind is rejected, not corrupt.
#[test]
fn other_versions_and_kinds_are_rejected_not_corrupt() {
    use exoglove_protocol::crc32c;
    let mut dec = Decoder::new();
    // Version 1 (before the latching Stop) and a future 3 are both refused.
    for (version, kind) in [(1u8, 0x03u8), (3, 0x03), (2, 0x7f)] {
        let mut raw = vec![version, kind, 1, 0, 0, 0];
        raw.extend(crc32c(&raw).to_le_bytes());
        let mut line = vec![0];
        line.extend(cobs_encode(&raw));
        line.push(0);
        let got: Vec<_> = dec.push(&line).collect();
        assert_eq!(got.len(), 1);
        let e = got[0].clone().unwrap_err();
        assert!(!e.is_corrupt(), "{e}");
        match e {
            DecodeError::UnsupportedVersion { found, supported } => {
                assert_eq!(found, version);
                assert_eq!(supported, 2);
            }
            DecodeError::UnknownKind { code } => assert_eq!(code, 0x7f),
            other => panic!("{other}"),
        }
    }
    assert_eq!(dec.stats().frames_rejected, 3);
    assert_eq!(dec.stats().frames_corrupt, 0);
}

/// Intact frames with bad fields are rejected with the field named.
#[test]
fn bad_fields_are_named() {
    use exoglove_protocol::crc32c;
    let cases: [(&[u8], &str); 4] = [
        // SetWatchdog with timeout 0.
        (
            &[2, 0x05, 1, 0, 0, 0, 0, 0],
            "SetWatchdog (0x05): timeout_ms = 0 is not allowed",
        ),
        // Ack of a glove->host kind.
        (
            &[2, 0x83, 1, 0, 0, 0, 0x81, 0],
            "Ack (0x83): command = 129 is not allowed",
        ),
        // Heartbeat with a trailing byte.
        (
            &[2, 0x03, 1, 0, 0, 0, 9],
            "Heartbeat (0x03) body of 5 bytes has trailing bytes: its fields take 4",
        ),
        // Actuate claiming 17 pressures.
        (
            &[2, 0x02, 1, 0, 0, 0, 0, 0, 0, 0, 17],
            "Actuate (0x02): pressures = 17 exceeds the maximum of 16",
        ),
    ];
    for (raw, message) in cases {
        let mut raw = raw.to_vec();
        raw.extend(crc32c(&raw).to_le_bytes());
        let mut line = vec![0];
        line.extend(cobs_encode(&raw));
        line.push(0);
        let mut dec = Decoder::new();
        let got: Vec<_> = dec.push(&line).collect();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].clone().unwrap_err().to_string(), message);
    }
}

/// COBS, written out here so the tests do not trust the codec's own encoder.
fn cobs_encode(data: &[u8]) -> Vec<u8> {
    let mut out = vec![0];
    let mut code_at = 0;
    for &b in data {
        if b == 0 {
            out[code_at] = u8::try_from(out.len() - code_at).unwrap();
            code_at = out.len();
            out.push(0);
        } else {
            out.push(b);
            if out.len() - code_at == 0xff {
                out[code_at] = 0xff;
                code_at = out.len();
                out.push(0);
            }
        }
    }
    out[code_at] = u8::try_from(out.len() - code_at).unwrap();
    out
}
