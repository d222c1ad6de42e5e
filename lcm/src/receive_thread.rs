//! A thread that owns an [`Lcm`] and keeps dispatching, so that channel and
//! keep-latest subscriptions fill while the caller's loop does other work.
//! Publish from any thread through a [`crate::Publisher`] meanwhile.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::error::{Error, Result};
use crate::transport::Lcm;

/// How often the thread looks at its stop flag when no message comes.
pub const STOP_CHECK_PERIOD: Duration = Duration::from_millis(20);

/// Runs `Lcm::handle_timeout` in a loop until stopped (or dropped).
pub struct ReceiveThread {
    stop: Arc<AtomicBool>,
    join: Option<JoinHandle<(Lcm, Result<()>)>>,
}

impl ReceiveThread {
    /// Moves `lcm` to a new thread named `name` that dispatches until
    /// [`ReceiveThread::stop`].
    pub fn spawn(mut lcm: Lcm, name: &str) -> Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let join = std::thread::Builder::new()
            .name(name.to_owned())
            .spawn(move || {
                let mut result = Ok(());
                while !flag.load(Ordering::Acquire) {
                    if let Err(e) = lcm.handle_timeout(STOP_CHECK_PERIOD) {
                        tracing::error!("LCM receive thread stops: {e}");
                        result = Err(e);
                        break;
                    }
                }
                (lcm, result)
            })
            .map_err(|e| Error::Thread(format!("spawn {name}: {e}")))?;
        Ok(Self {
            stop,
            join: Some(join),
        })
    }

    /// False once the loop ended (stopped, or `handle` failed).
    pub fn is_running(&self) -> bool {
        self.join.as_ref().is_some_and(|j| !j.is_finished())
    }

    /// Stops the loop and gives the `Lcm` back, or the error that ended it.
    pub fn stop(mut self) -> Result<Lcm> {
        self.stop.store(true, Ordering::Release);
        let join = self.join.take().expect("joined only here or in drop");
        match join.join() {
            Ok((lcm, Ok(()))) => Ok(lcm),
            Ok((_, Err(e))) => Err(e),
            Err(_) => Err(Error::Thread("receive thread panicked".into())),
        }
    }
}

impl Drop for ReceiveThread {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}
