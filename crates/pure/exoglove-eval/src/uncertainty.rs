//! How sure is a median of a few hundred trials? Seeded bootstrap intervals
//! for one method's median, and *paired* comparisons of two methods.
//!
//! Every method of a trial sees the same hand and ruler values, and methods
//! that share blocks share their placement errors (common random numbers,
//! [`crate::simulate`]). So two methods are compared by resampling whole
//! trials: the bootstrap draws trial indices with replacement and takes the
//! difference of the two medians on the same draw. That interval is much
//! narrower than the one two independent runs would give, and it is the
//! right one for "is A better than B on these sessions".
//!
//! A ranking is split into groups where an adjacent step is not
//! significant: `a < b ~ c < d` says the 95% interval of the difference of
//! the medians of `b` and `c` contains zero. The steps are between
//! neighbours only (`a ~ b` and `b ~ c` do not make `a ~ c`).
//!
//! Failed trials count as infinitely bad (as in [`crate::stats::Summary`]);
//! two infinite medians differ by zero.

use crate::simulate::{Purpose, stream};
use crate::stats::quantile;
use rand::RngExt;

/// Bootstrap resamples per interval. 2000 puts the 2.5% and 97.5%
/// quantiles of the resampled medians on 50 draws each.
pub const RESAMPLES: usize = 2000;

/// Coverage of the intervals.
pub const LEVEL: f64 = 0.95;

/// A closed interval `[lo, hi]` in the unit of the figures (radians here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// Whether `x` lies in the interval.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Half the width.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.hi - self.lo)
    }
}

/// The median of `v` (reorders it); infinite values sort last. Equal to
/// `quantile(sorted v, 0.5)`, by selection instead of a sort.
#[allow(
    clippy::float_cmp,
    reason = "equal neighbours are the median exactly, as in stats::quantile"
)]
fn median_of(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    let k = (n - 1) / 2;
    let (_, lo, right) = v.select_nth_unstable_by(k, f64::total_cmp);
    let lo = *lo;
    if n % 2 == 1 {
        return lo;
    }
    let hi = right.iter().copied().min_by(f64::total_cmp).unwrap_or(lo);
    if hi.is_infinite() || lo == hi {
        return hi;
    }
    0.5 * (lo + hi)
}

/// `a - b`, with two equal values (two infinities too) differing by zero.
#[allow(
    clippy::float_cmp,
    reason = "exact: two failed (infinite) medians, or the same figures"
)]
fn difference(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { a - b }
}

/// The interval between the `(1 - LEVEL) / 2` and `(1 + LEVEL) / 2`
/// quantiles of `stats` (reorders it).
fn percentile_interval(stats: &mut [f64]) -> Interval {
    stats.sort_unstable_by(f64::total_cmp);
    let tail = (1.0 - LEVEL) / 2.0;
    Interval {
        lo: quantile(stats, tail),
        hi: quantile(stats, 1.0 - tail),
    }
}

/// Percentile-bootstrap interval of the median of `values`, from the
/// stream `(seed, index)`. Deterministic in its arguments.
pub fn median_interval(values: &[f64], seed: u64, index: u64) -> Interval {
    let n = values.len();
    if n == 0 {
        return Interval {
            lo: f64::NAN,
            hi: f64::NAN,
        };
    }
    let mut rng = stream(seed, Purpose::Bootstrap, index, 0);
    let mut draw = vec![0.0; n];
    let mut medians: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            for d in draw.iter_mut() {
                *d = values[rng.random_range(0..n)];
            }
            median_of(&mut draw)
        })
        .collect();
    percentile_interval(&mut medians)
}

/// A paired comparison of two methods' per-trial figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// `median(b) - median(a)`: positive when `a` is better.
    pub difference: f64,
    /// Paired-bootstrap interval of `difference`.
    pub interval: Interval,
    /// Share of the trials in which `a`'s figure is smaller than `b`'s
    /// (ties count half).
    pub share_a_better: f64,
}

impl Comparison {
    /// Whether the interval contains zero: the data do not order the two.
    pub fn tied(&self) -> bool {
        self.interval.contains(0.0)
    }
}

/// Paired comparison of `a` and `b` (the same trials, in the same order),
/// resampled from the stream `(seed, index)`.
///
/// # Panics
/// If `a` and `b` differ in length (a programming error: both come from
/// one evaluation).
pub fn compare(a: &[f64], b: &[f64], seed: u64, index: u64) -> Comparison {
    assert_eq!(a.len(), b.len(), "paired figures of one evaluation");
    let n = a.len();
    let median_diff = difference(median_of(&mut b.to_vec()), median_of(&mut a.to_vec()));
    if n == 0 {
        return Comparison {
            difference: f64::NAN,
            interval: Interval {
                lo: f64::NAN,
                hi: f64::NAN,
            },
            share_a_better: f64::NAN,
        };
    }
    let share = a
        .iter()
        .zip(b)
        .map(|(x, y)| match x.total_cmp(y) {
            core::cmp::Ordering::Less => 1.0,
            core::cmp::Ordering::Equal => 0.5,
            core::cmp::Ordering::Greater => 0.0,
        })
        .sum::<f64>()
        / n as f64;
    let mut rng = stream(seed, Purpose::Bootstrap, index, 1);
    let (mut da, mut db) = (vec![0.0; n], vec![0.0; n]);
    let mut diffs: Vec<f64> = (0..RESAMPLES)
        .map(|_| {
            for (x, y) in da.iter_mut().zip(db.iter_mut()) {
                let k = rng.random_range(0..n);
                *x = a[k];
                *y = b[k];
            }
            difference(median_of(&mut db), median_of(&mut da))
        })
        .collect();
    Comparison {
        difference: median_diff,
        interval: percentile_interval(&mut diffs),
        share_a_better: share,
    }
}

/// One step of a ranking: `better` (index into the methods) before `worse`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The method ranked first of the two.
    pub better: usize,
    /// The method ranked next.
    pub worse: usize,
    /// `better` against `worse`.
    pub comparison: Comparison,
}

/// Methods ordered by their median, with the significance of each step.
#[derive(Debug, Clone, PartialEq)]
pub struct Ranking {
    /// Method indices, smallest median first (stable for equal medians).
    pub order: Vec<usize>,
    /// `order[i]` against `order[i + 1]`.
    pub steps: Vec<Step>,
}

impl Ranking {
    /// Ranks `figures[method][trial]` by median, comparing neighbours with
    /// bootstrap streams derived from `seed` and `index_base`.
    pub fn of(figures: &[Vec<f64>], seed: u64, index_base: u64) -> Ranking {
        let medians: Vec<f64> = figures.iter().map(|f| median_of(&mut f.clone())).collect();
        let mut order: Vec<usize> = (0..figures.len()).collect();
        order.sort_by(|&i, &j| medians[i].total_cmp(&medians[j]));
        let steps = order
            .windows(2)
            .map(|w| {
                // Keyed by the pair, not the position, so adding a method
                // elsewhere does not redraw this step's resamples.
                let index = index_base + (w[0] as u64) * 1024 + w[1] as u64;
                Step {
                    better: w[0],
                    worse: w[1],
                    comparison: compare(&figures[w[0]], &figures[w[1]], seed, index),
                }
            })
            .collect();
        Ranking { order, steps }
    }

    /// The groups of the ranking: a new group starts after every step that
    /// is significant.
    pub fn groups(&self) -> Vec<Vec<usize>> {
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, &m) in self.order.iter().enumerate() {
            let starts = i == 0 || !self.steps[i - 1].comparison.tied();
            if starts {
                groups.push(vec![m]);
            } else if let Some(g) = groups.last_mut() {
                g.push(m);
            }
        }
        groups
    }

    /// `a < b ~ c < d` with the given names.
    pub fn text(&self, name: impl Fn(usize) -> String) -> String {
        let mut s = String::new();
        for (i, &m) in self.order.iter().enumerate() {
            if i > 0 {
                s += if self.steps[i - 1].comparison.tied() {
                    " ~ "
                } else {
                    " < "
                };
            }
            s += &name(m);
        }
        s
    }
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "the identities are exact: same draws, same arithmetic"
)]
mod tests {
    use super::*;

    fn spread(n: usize, centre: f64, width: f64) -> Vec<f64> {
        // A deterministic, shuffled-looking sample around `centre`, with
        // distinct values (golden-ratio steps).
        (0..n)
            .map(|i| centre + width * ((i as f64 * 0.618_033_988_749_895).fract() - 0.5))
            .collect()
    }

    #[test]
    fn the_median_interval_holds_the_median_and_narrows_with_more_trials() {
        let small = spread(50, 1.0, 1.0);
        let large = spread(800, 1.0, 1.0);
        let (a, b) = (median_interval(&small, 1, 0), median_interval(&large, 1, 0));
        assert!(a.contains(1.0) && b.contains(1.0), "{a:?} {b:?}");
        assert!(b.half_width() < 0.5 * a.half_width(), "{a:?} {b:?}");
        assert_eq!(a, median_interval(&small, 1, 0), "seeded");
        assert_ne!(a, median_interval(&small, 2, 0), "the seed matters");
    }

    #[test]
    fn a_constant_shift_is_significant_when_paired_and_noise_is_not() {
        // b = a + 0.05 in every trial: a large spread across trials, but
        // the paired difference is exact.
        let a = spread(300, 1.0, 2.0);
        let b: Vec<f64> = a.iter().map(|x| x + 0.05).collect();
        let c = compare(&a, &b, 3, 0);
        assert!((c.difference - 0.05).abs() < 1e-12, "{c:?}");
        assert!(!c.tied() && c.interval.lo > 0.04, "{c:?}");
        assert_eq!(c.share_a_better, 1.0);
        // The same two samples, unpaired (b reversed): the medians still
        // differ by 0.05, but the spread hides it.
        let mut r = b.clone();
        r.reverse();
        assert!(compare(&a, &r, 3, 0).tied());
    }

    #[test]
    fn rankings_group_the_ties_and_name_the_order() {
        let a = spread(200, 1.0, 0.2);
        let b: Vec<f64> = a.iter().map(|x| x + 0.5).collect();
        let mut c = b.clone();
        c.rotate_left(1); // same distribution as b, unpaired
        let r = Ranking::of(&[c.clone(), a.clone(), b.clone()], 1, 0);
        assert_eq!(r.order[0], 1, "a has the smallest median");
        let groups = r.groups();
        assert_eq!(groups.len(), 2, "{groups:?}");
        assert_eq!(groups[0], vec![1]);
        let names = ["c", "a", "b"];
        let text = r.text(|i| names[i].to_owned());
        assert!(text == "a < c ~ b" || text == "a < b ~ c", "{text}");
    }

    proptest::proptest! {
        #[test]
        fn the_selection_median_is_the_sorted_median(
            mut v in proptest::collection::vec(
                proptest::prop_oneof![9 => -1e3..1e3f64, 1 => proptest::strategy::Just(f64::INFINITY)],
                1..60,
            )
        ) {
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let want = quantile(&sorted, 0.5);
            let got = median_of(&mut v);
            proptest::prop_assert!(
                got == want || (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{} vs {}", got, want
            );
        }
    }

    proptest::proptest! {
        // Each case runs two bootstraps of 2000 resamples.
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        #[test]
        fn swapping_the_methods_negates_the_comparison(
            a in proptest::collection::vec(0.0..1.0f64, 2..40),
            shift in -0.5..0.5f64,
        ) {
            let b: Vec<f64> = a.iter().rev().map(|x| x + shift).collect();
            let (ab, ba) = (compare(&a, &b, 5, 0), compare(&b, &a, 5, 0));
            proptest::prop_assert!((ab.difference + ba.difference).abs() < 1e-12);
            proptest::prop_assert!((ab.share_a_better + ba.share_a_better - 1.0).abs() < 1e-12);
            // Same resampled indices: the intervals mirror each other.
            proptest::prop_assert!((ab.interval.lo + ba.interval.hi).abs() < 1e-12);
            proptest::prop_assert_eq!(ab.tied(), ba.tied());
        }
    }

    #[test]
    fn failures_count_as_worst_and_two_failed_medians_tie() {
        let a = vec![f64::INFINITY; 10];
        let c = compare(&a, &a, 1, 0);
        assert_eq!(c.difference, 0.0);
        assert!(c.tied());
        let b = vec![1.0; 10];
        let c = compare(&b, &a, 1, 0);
        assert!(c.difference.is_infinite() && !c.tied(), "{c:?}");
    }
}
