//! Errors of the transport. Creation errors carry the cause and the fix,
//! because a wrong multicast setup is the most common first-run failure.

use thiserror::Error;

/// Why an LCM operation failed.
#[derive(Debug, Error)]
pub enum Error {
    /// `lcm_create` (or its receive set-up) failed for this URL.
    #[error("cannot open LCM at {url}: {reason}\n  fix: {hint}")]
    Create {
        url: String,
        reason: String,
        hint: String,
    },
    /// The URL is malformed or names an unsupported option; caught before liblcm sees it.
    #[error("invalid LCM URL {url:?}: {reason}")]
    InvalidUrl { url: String, reason: String },
    /// Channel names must be 1..=63 ASCII bytes without NUL (liblcm's limit,
    /// and Java's tools mangle non-ASCII).
    #[error("invalid channel name {channel:?}: {reason}")]
    InvalidChannel {
        channel: String,
        reason: &'static str,
    },
    /// The channel regex was rejected by GLib's regex engine.
    #[error("subscribe to {pattern:?} failed: {reason}")]
    Subscribe { pattern: String, reason: String },
    /// A typed message could not be encoded.
    #[error("encoding {type_name} for channel {channel} failed: {source}")]
    Encode {
        channel: String,
        type_name: &'static str,
        #[source]
        source: lcm_codec::EncodeError,
    },
    /// liblcm refused to send (socket error, or the message exceeds liblcm's limits).
    #[error("publish of {len} bytes on {channel} failed")]
    Publish { channel: String, len: usize },
    /// `lcm_handle` returned an error (e.g. the provider is closed, or a log
    /// file being read has ended).
    #[error("lcm_handle failed{detail}")]
    Handle { detail: String },
    /// `poll` on the LCM file descriptor failed.
    #[error("poll on the LCM file descriptor failed: {0}")]
    Poll(#[source] std::io::Error),
    /// The subscription does not belong to this `Lcm` or was already removed.
    #[error("unknown subscription {0}")]
    UnknownSubscription(u64),
    /// The receive thread could not be started or panicked.
    #[error("receive thread: {0}")]
    Thread(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
