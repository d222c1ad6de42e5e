//! The tools' side of LCM: open the bus, and collect raw traffic into the
//! caller's loop (the handler only queues; the caller's state does the rest).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use lcm::Lcm;

/// One message as received.
pub struct Raw {
    pub channel: String,
    /// Receive time, µs since the epoch.
    pub recv_utime: i64,
    pub data: Vec<u8>,
}

/// Dispatch what is already waiting, then wait up to `budget` for more.
/// Returns when the budget is spent or nothing more came.
pub fn pump_lcm(lcm: &mut Lcm, budget: Duration) -> Result<()> {
    let deadline = Instant::now() + budget;
    lcm.handle_pending().context("receiving LCM traffic")?;
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        if left.is_zero() || !lcm.handle_timeout(left).context("receiving LCM traffic")? {
            break;
        }
    }
    Ok(())
}

/// Open LCM at `url` with a clear error.
pub fn open(url: &str) -> Result<Lcm> {
    Lcm::new(Some(url)).with_context(|| format!("opening LCM at {url}"))
}

/// Every message on channels matching `pattern`, queued for [`RawTap::pump`].
pub struct RawTap {
    pub lcm: Lcm,
    rx: mpsc::Receiver<Raw>,
    _sub: lcm::Subscription,
}

impl RawTap {
    pub fn new(mut lcm: Lcm, pattern: &str) -> Result<Self> {
        let (tx, rx) = mpsc::channel();
        let sub = lcm
            .subscribe_raw_regex(pattern, move |info, data| {
                let _ = tx.send(Raw {
                    channel: info.channel.to_owned(),
                    recv_utime: info.recv_utime,
                    data: data.to_vec(),
                });
            })
            .with_context(|| format!("subscribing to {pattern:?}"))?;
        // Do not lose bursts while the caller draws.
        lcm.set_queue_capacity(&sub, 0)?;
        Ok(RawTap { lcm, rx, _sub: sub })
    }

    /// Handle traffic for up to `budget`, passing each message to `f`.
    pub fn pump(&mut self, budget: Duration, mut f: impl FnMut(Raw)) -> Result<()> {
        let deadline = Instant::now() + budget;
        self.lcm.handle_pending().context("receiving LCM traffic")?;
        while let Ok(m) = self.rx.try_recv() {
            f(m);
        }
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            if left.is_zero() {
                break;
            }
            self.lcm
                .handle_timeout(left)
                .context("receiving LCM traffic")?;
            while let Ok(m) = self.rx.try_recv() {
                f(m);
            }
        }
        while let Ok(m) = self.rx.try_recv() {
            f(m);
        }
        Ok(())
    }
}
