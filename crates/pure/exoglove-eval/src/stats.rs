//! Distribution summaries of per-trial figures.

/// Quantile `q` (0..=1) of sorted values, linear interpolation between
/// order statistics (numpy's default, "type 7"). Infinite values (failed
/// trials) sort last; a quantile that touches one is infinite.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (n - 1) as f64;
    // pos is in [0, n - 1].
    #[allow(clippy::cast_possible_truncation)]
    let i = pos.floor() as usize;
    let frac = pos - i as f64;
    let lo = sorted[i];
    if frac == 0.0 || i + 1 >= n {
        return lo;
    }
    let hi = sorted[i + 1];
    if hi.is_infinite() {
        return hi;
    }
    lo + frac * (hi - lo)
}

/// Median, quartiles, p90, mean and max of one figure over the trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Median.
    pub median: f64,
    /// First quartile.
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// 10th percentile (lower whisker of the box plots).
    pub p10: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Mean of the finite values.
    pub mean: f64,
    /// Largest finite value.
    pub worst: f64,
}

impl Summary {
    /// Summarises `values` (failed trials as `f64::INFINITY`).
    pub fn of(values: &[f64]) -> Summary {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        let mean = if finite.is_empty() {
            f64::NAN
        } else {
            finite.iter().sum::<f64>() / finite.len() as f64
        };
        Summary {
            median: quantile(&v, 0.5),
            q1: quantile(&v, 0.25),
            q3: quantile(&v, 0.75),
            p10: quantile(&v, 0.1),
            p90: quantile(&v, 0.9),
            mean,
            worst: finite.last().copied().unwrap_or(f64::NAN),
        }
    }

    /// `q3 - q1`.
    pub fn iqr(&self) -> f64 {
        self.q3 - self.q1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_like_numpy() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile(&v, 0.5) - 2.5).abs() < 1e-12);
        assert!((quantile(&v, 0.25) - 1.75).abs() < 1e-12);
        assert!((quantile(&v, 0.9) - 3.7).abs() < 1e-12);
        let s = Summary::of(&[3.0, f64::INFINITY, 1.0, 2.0]);
        assert!((s.median - 2.5).abs() < 1e-12);
        assert!(s.p90.is_infinite());
        assert!((s.mean - 2.0).abs() < 1e-12);
        assert!((s.worst - 3.0).abs() < 1e-12);
    }
}
