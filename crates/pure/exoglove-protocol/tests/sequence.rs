//! Properties of the sequence tracker: gaps, duplicates, reordering, wraparound.
// Stream lengths here are a few thousand, far below u32::MAX.
#![allow(clippy::cast_possible_truncation)]

use exoglove_protocol::{REORDER_WINDOW, SeqEvent, SequenceTracker};
use proptest::prelude::*;

fn run(seqs: &[u32]) -> (SequenceTracker, Vec<SeqEvent>) {
    let mut t = SequenceTracker::new();
    let events = seqs.iter().map(|&s| t.observe(s)).collect();
    (t, events)
}

/// Starting points that exercise the wrap.
fn start() -> impl Strategy<Value = u32> {
    prop_oneof![any::<u32>(), (u32::MAX - 300)..=u32::MAX]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// An unbroken stream is all in order, loses nothing, and counts its wraps.
    #[test]
    fn contiguous_stream_is_in_order(start in start(), n in 1usize..2000) {
        let seqs: Vec<u32> = (0..n as u32).map(|i| start.wrapping_add(i)).collect();
        let (t, events) = run(&seqs);
        prop_assert_eq!(events[0], SeqEvent::First { seq: start });
        let mut wraps = 0;
        for (w, e) in seqs.windows(2).zip(&events[1..]) {
            let wrapped = w[1] == 0;
            wraps += u64::from(wrapped);
            prop_assert_eq!(*e, SeqEvent::InOrder { seq: w[1], wrapped });
        }
        let s = t.stats();
        prop_assert_eq!((s.lost, s.gaps, s.duplicates, s.late, s.wraps), (0, 0, 0, 0, wraps));
        prop_assert_eq!(s.received, n as u64);
    }

    /// Dropping frames (not the first or last): lost equals the number dropped,
    /// and the gaps' `missing` add up to it.
    #[test]
    fn drops_are_counted_exactly(
        start in start(),
        keep in proptest::collection::vec(prop::bool::weighted(0.8), 2..3000),
    ) {
        let n = keep.len();
        let seqs: Vec<u32> = (0..n)
            .filter(|&i| i == 0 || i == n - 1 || keep[i])
            .map(|i| start.wrapping_add(i as u32))
            .collect();
        let dropped = n - seqs.len();
        let (t, events) = run(&seqs);
        let missing: u64 = events
            .iter()
            .map(|e| match e {
                SeqEvent::Gap { missing, .. } => u64::from(*missing),
                _ => 0,
            })
            .sum();
        prop_assert_eq!(missing, dropped as u64);
        prop_assert_eq!(t.stats().lost, dropped as u64);
        prop_assert_eq!(t.stats().duplicates + t.stats().late + t.stats().stale, 0);
        prop_assert_eq!(t.highest(), Some(start.wrapping_add(n as u32 - 1)));
    }

    /// Repeating recent frames: each repeat is a duplicate, nothing is lost.
    #[test]
    fn duplicates_are_flagged(
        start in start(),
        n in 2usize..1000,
        repeats in proptest::collection::vec((any::<prop::sample::Index>(), 1u32..REORDER_WINDOW), 0..50),
    ) {
        let mut seqs: Vec<u32> = (0..n as u32).map(|i| start.wrapping_add(i)).collect();
        let mut inserted = 0u64;
        // Insert, at position i, a repeat of a number already sent within the window.
        for (at, back) in repeats {
            let i = 1 + at.index(seqs.len() - 1);
            let latest = seqs[..i].iter().copied().max_by_key(|s| s.wrapping_sub(start)).unwrap();
            let back = back.min(latest.wrapping_sub(start));
            seqs.insert(i, latest.wrapping_sub(back));
            inserted += 1;
        }
        let (t, _) = run(&seqs);
        prop_assert_eq!(t.stats().duplicates, inserted);
        prop_assert_eq!(t.stats().lost, 0);
        prop_assert_eq!(t.stats().late, 0);
    }

    /// Swapping neighbours (UDP reordering): a gap then a late frame; in the end nothing is lost.
    #[test]
    fn reordering_is_recovered(
        start in start(),
        n in 4usize..1000,
        swaps in proptest::collection::vec(any::<prop::sample::Index>(), 0..40),
    ) {
        let mut seqs: Vec<u32> = (0..n as u32).map(|i| start.wrapping_add(i)).collect();
        // Disjoint adjacent swaps, never touching the first number.
        let mut used = vec![false; n];
        let mut swapped = 0u64;
        for s in swaps {
            let i = 1 + s.index(n - 2);
            if !used[i] && !used[i + 1] {
                seqs.swap(i, i + 1);
                used[i] = true;
                used[i + 1] = true;
                swapped += 1;
            }
        }
        let (t, events) = run(&seqs);
        prop_assert_eq!(t.stats().late, swapped);
        prop_assert_eq!(t.stats().gaps, swapped);
        prop_assert_eq!(t.stats().lost, 0);
        prop_assert_eq!(t.stats().duplicates, 0);
        let late = events.iter().filter(|e| matches!(e, SeqEvent::Late { behind: 1, .. })).count();
        prop_assert_eq!(late as u64, swapped);
    }

    /// Any sequence of numbers: no panic, and every observation is counted once.
    #[test]
    fn any_sequence_is_classified(seqs in proptest::collection::vec(any::<u32>(), 0..500)) {
        let (t, events) = run(&seqs);
        let s = t.stats();
        prop_assert_eq!(s.received, seqs.len() as u64);
        let firsts = events.iter().filter(|e| matches!(e, SeqEvent::First { .. })).count() as u64;
        let in_order = events.iter().filter(|e| matches!(e, SeqEvent::InOrder { .. })).count() as u64;
        prop_assert_eq!(firsts, u64::from(!seqs.is_empty()));
        prop_assert_eq!(
            firsts + in_order + s.gaps + s.duplicates + s.late + s.stale + s.restarts,
            s.received
        );
    }
}

#[test]
fn far_behind_is_stale_then_restart() {
    let mut t = SequenceTracker::with_restart_after(1000);
    t.observe(5000);
    assert_eq!(
        t.observe(4500),
        SeqEvent::Stale {
            seq: 4500,
            behind: 500
        }
    );
    assert_eq!(
        t.observe(0),
        SeqEvent::Restart {
            previous: 5000,
            seq: 0
        }
    );
    assert_eq!(
        t.observe(1),
        SeqEvent::InOrder {
            seq: 1,
            wrapped: false
        }
    );
    assert_eq!(t.stats().restarts, 1);
    assert_eq!(t.stats().stale, 1);
}

#[test]
fn before_the_first_number_is_stale_not_late() {
    let mut t = SequenceTracker::new();
    t.observe(10);
    t.observe(12);
    assert_eq!(t.observe(9), SeqEvent::Stale { seq: 9, behind: 3 });
    assert_eq!(t.stats().lost, 1); // 11 is still missing
    assert_eq!(t.observe(11), SeqEvent::Late { seq: 11, behind: 1 });
    assert_eq!(t.stats().lost, 0);
}

#[test]
fn reset_forgets_the_stream() {
    let mut t = SequenceTracker::new();
    t.observe(7);
    t.reset();
    assert_eq!(t.observe(100_000), SeqEvent::First { seq: 100_000 });
    assert_eq!(t.expected(), Some(100_001));
}
