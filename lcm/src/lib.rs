//! LCM transport for foothold: a safe API over Debian's liblcm (bindgen),
//! plus the lcm-logger event-log format in pure Rust and log playback.
//!
//! - [`Lcm`]: create from a URL, publish raw or typed, subscribe to a channel
//!   or regex with a typed handler or into a crossbeam channel
//!   ([`Delivery::Queue`] or [`Delivery::KeepLatest`]), handle with a
//!   timeout, `fileno` for poll loops.
//! - Bad packets (wrong fingerprint, truncated, bad lengths) are counted per
//!   subscription ([`SubscriptionStats`]) and logged via `tracing`, at most
//!   once a second per subscription; a panicking handler is caught and
//!   counted, never unwound into C.
//! - [`eventlog`]: read and write log files; [`playback`]: replay onto LCM.
//!
//! Threading rules are in the [`transport`] module docs.
//!
//! ```
//! use std::time::Duration;
//! use lcm::{Delivery, Lcm};
//! use lcmtypes::foothold::process_status_t;
//!
//! // memq:// stays in-process; products use udpm:// (the default URL).
//! let mut lcm = Lcm::new(Some("memq://"))?;
//! let (sub, latest) =
//!     lcm.subscribe_channel::<process_status_t>("PROCESS_STATUS", Delivery::KeepLatest)?;
//! for ticks in 0..3 {
//!     lcm.publish("PROCESS_STATUS", &process_status_t { ticks, ..Default::default() })?;
//! }
//! lcm.handle_pending()?;
//! assert_eq!(latest.try_recv().unwrap().msg.ticks, 2); // the newest, not the first
//! assert_eq!(sub.stats().replaced, 2);
//! assert!(!lcm.handle_timeout(Duration::from_millis(1))?);
//! # Ok::<(), lcm::Error>(())
//! ```

mod channel;
mod error;
mod ffi;
mod rate_limit;
mod receive_thread;
mod subscription;
pub mod transport;
mod url;

pub mod eventlog;
pub mod playback;

pub use channel::{exact_pattern, validate_channel, MAX_CHANNEL_LEN};
pub use error::{Error, Result};
pub use lcm_codec::Message;
pub use receive_thread::{ReceiveThread, STOP_CHECK_PERIOD};
pub use subscription::{Delivery, Received, RecvInfo, SubscriptionStats};
pub use transport::{Lcm, Publisher, Subscription, MAX_DRAIN};
pub use url::{
    parse_udpm, resolve_url, with_default_recv_buf, UdpmTarget, DEFAULT_RECV_BUF_SIZE, DEFAULT_URL,
    URL_ENV,
};

/// liblcm's version this crate was built against, e.g. (1, 3, 1).
pub const LIBLCM_VERSION: (u32, u32, u32) = (
    ffi::LCM_MAJOR_VERSION,
    ffi::LCM_MINOR_VERSION,
    ffi::LCM_MICRO_VERSION,
);
