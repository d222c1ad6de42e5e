//! Per-tick timing without allocation: a histogram of 1 µs bins (the last bin collects
//! everything slower), from which the run's median and p99 are read at the end.

/// Histogram of durations in whole microseconds.
#[derive(Clone, Debug)]
pub struct TickStats {
    bins: Vec<u32>,
    count: u64,
    max_us: f64,
}

impl TickStats {
    /// Bins up to `max_us`; slower ticks land in the last bin (and in `max`).
    pub fn new(max_us: usize) -> Self {
        Self {
            bins: vec![0; max_us.max(1) + 1],
            count: 0,
            max_us: 0.0,
        }
    }

    pub fn record(&mut self, us: f64) {
        if !us.is_finite() || us < 0.0 {
            return;
        }
        let last = self.bins.len() - 1;
        let i = (us as usize).min(last);
        self.bins[i] = self.bins[i].saturating_add(1);
        self.count += 1;
        self.max_us = self.max_us.max(us);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max(&self) -> f64 {
        self.max_us
    }

    /// The q-quantile (0..1) to the bin's resolution, the bin's upper edge [µs].
    pub fn quantile(&self, q: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((self.count as f64 * q.clamp(0.0, 1.0)).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (i, n) in self.bins.iter().enumerate() {
            seen += *n as u64;
            if seen >= rank {
                return Some(if i + 1 == self.bins.len() {
                    self.max_us
                } else {
                    (i + 1) as f64
                });
            }
        }
        Some(self.max_us)
    }

    /// One line for logs: "N ticks, median … us, p99 … us, max … us".
    pub fn summary(&self) -> String {
        match (self.quantile(0.5), self.quantile(0.99)) {
            (Some(m), Some(p)) => format!(
                "{} ticks, median {m:.0} us, p99 {p:.0} us, max {:.0} us",
                self.count, self.max_us
            ),
            _ => "no ticks".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_a_sorted_sample_to_the_bin_width() {
        let mut s = TickStats::new(1000);
        // 1..=100 µs plus 0.5 within each bin: median rank 50 → bin 50 → 51 µs.
        for k in 1..=100 {
            s.record(k as f64 + 0.5);
        }
        assert_eq!(s.count(), 100);
        assert_eq!(s.quantile(0.5), Some(51.0));
        assert_eq!(s.quantile(0.99), Some(100.0));
        assert_eq!(s.quantile(1.0), Some(101.0));
        assert!((s.max() - 100.5).abs() < 1e-12);
    }

    #[test]
    fn slow_ticks_are_kept_in_the_last_bin_and_the_max() {
        let mut s = TickStats::new(10);
        s.record(3.0);
        s.record(5000.0);
        s.record(f64::NAN);
        assert_eq!(s.count(), 2);
        assert_eq!(s.quantile(1.0), Some(5000.0));
        assert!(TickStats::new(10).quantile(0.5).is_none());
    }
}
