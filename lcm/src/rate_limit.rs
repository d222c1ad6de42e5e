//! At most one log line per interval per subscription, so a flood of bad
//! packets cannot flood the log (or slow the receive path).

use std::time::{Duration, Instant};

/// Decides whether an event may be logged now, and how many were held back.
#[derive(Debug)]
pub struct RateLimit {
    interval: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl RateLimit {
    pub fn new(interval: Duration) -> Self {
        Self {
            interval,
            last: None,
            suppressed: 0,
        }
    }

    /// `Some(n)` when this event should be logged, `n` being how many were
    /// suppressed since the last logged one; `None` to stay quiet.
    pub fn allow(&mut self, now: Instant) -> Option<u64> {
        match self.last {
            Some(t) if now.duration_since(t) < self.interval => {
                self.suppressed += 1;
                None
            }
            _ => {
                self.last = Some(now);
                Some(std::mem::take(&mut self.suppressed))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_per_interval_and_counts_the_rest() {
        let mut r = RateLimit::new(Duration::from_secs(1));
        let t0 = Instant::now();
        assert_eq!(r.allow(t0), Some(0));
        for k in 1..=5 {
            assert_eq!(r.allow(t0 + Duration::from_millis(100 * k)), None);
        }
        assert_eq!(r.allow(t0 + Duration::from_millis(1000)), Some(5));
        assert_eq!(r.allow(t0 + Duration::from_millis(1001)), None);
    }
}
