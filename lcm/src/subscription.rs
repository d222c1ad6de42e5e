//! One subscription's state as seen from the C callback: what to do with a
//! packet (decode, deliver), and counters of what happened.
//!
//! Everything that can fail or panic on the receive path runs inside
//! [`trampoline`], which never lets a panic unwind into liblcm.

use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender, TrySendError};
use lcm_codec::{DecodeError, Message};

use crate::ffi;
use crate::rate_limit::RateLimit;

/// What liblcm told us about one received message.
#[derive(Debug, Clone, Copy)]
pub struct RecvInfo<'a> {
    /// The channel it arrived on (matters for regex subscriptions).
    pub channel: &'a str,
    /// Receive time, µs since the Unix epoch (kernel timestamp when available).
    pub recv_utime: i64,
    /// Payload size in bytes (the encoded message, fingerprint included).
    pub size: usize,
}

/// A decoded message delivered through a crossbeam channel.
#[derive(Debug, Clone)]
pub struct Received<T> {
    /// The channel it arrived on; shared, so an exact subscription does not
    /// allocate per message.
    pub channel: Arc<str>,
    /// Receive time, µs since the Unix epoch.
    pub recv_utime: i64,
    pub msg: T,
}

/// How messages reach a crossbeam [`Receiver`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// A FIFO of this many messages; when it is full the new message is
    /// dropped and counted (`dropped_queue_full`).
    Queue(usize),
    /// Only the newest message is kept: a new one replaces an unread one
    /// (counted in `replaced`). For control loops that want the latest state,
    /// never a stale one. liblcm's own per-subscription queue is made
    /// unbounded for this mode, because when full it drops the *newest*.
    KeepLatest,
}

/// Counters of one subscription, updated from the receive path.
#[derive(Debug, Default)]
pub(crate) struct Counters {
    received: AtomicU64,
    delivered: AtomicU64,
    wrong_fingerprint: AtomicU64,
    malformed: AtomicU64,
    handler_panics: AtomicU64,
    dropped_queue_full: AtomicU64,
    replaced: AtomicU64,
}

/// A snapshot of a subscription's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SubscriptionStats {
    /// Packets liblcm handed to this subscription.
    pub received: u64,
    /// Messages decoded and given to the handler / put in the channel.
    pub delivered: u64,
    /// Packets whose 8-byte fingerprint is not the subscribed type's.
    pub wrong_fingerprint: u64,
    /// Packets with the right fingerprint that still failed to decode
    /// (truncated, bad length field, bad string, trailing bytes), or too
    /// short to hold a fingerprint at all.
    pub malformed: u64,
    /// User handler invocations that panicked (caught; the subscription goes on).
    pub handler_panics: u64,
    /// Messages dropped because a [`Delivery::Queue`] was full.
    pub dropped_queue_full: u64,
    /// Unread messages replaced by a newer one in [`Delivery::KeepLatest`].
    pub replaced: u64,
}

impl SubscriptionStats {
    /// All packets that failed to decode.
    pub fn decode_errors(&self) -> u64 {
        self.wrong_fingerprint + self.malformed
    }
}

impl Counters {
    pub(crate) fn snapshot(&self) -> SubscriptionStats {
        let l = |a: &AtomicU64| a.load(Ordering::Relaxed);
        SubscriptionStats {
            received: l(&self.received),
            delivered: l(&self.delivered),
            wrong_fingerprint: l(&self.wrong_fingerprint),
            malformed: l(&self.malformed),
            handler_panics: l(&self.handler_panics),
            dropped_queue_full: l(&self.dropped_queue_full),
            replaced: l(&self.replaced),
        }
    }
}

fn bump(a: &AtomicU64) {
    a.fetch_add(1, Ordering::Relaxed);
}

/// Interval between two log lines about the same subscription's bad input.
const LOG_INTERVAL: Duration = Duration::from_secs(1);

/// Shared by the sinks: counters, the rate limiter and the subscription's
/// name for log lines.
pub(crate) struct SinkCtx {
    pub(crate) counters: Arc<Counters>,
    pattern: String,
    type_name: &'static str,
    limit: RateLimit,
}

impl SinkCtx {
    fn decode_failed(&mut self, info: &RecvInfo<'_>, err: &DecodeError) {
        if matches!(err, DecodeError::Fingerprint { .. }) {
            bump(&self.counters.wrong_fingerprint);
        } else {
            bump(&self.counters.malformed);
        }
        if let Some(suppressed) = self.limit.allow(Instant::now()) {
            tracing::warn!(
                subscription = %self.pattern,
                channel = info.channel,
                expected_type = self.type_name,
                size = info.size,
                suppressed,
                "dropping a message that does not decode: {err}"
            );
        }
    }

    fn handler_panicked(&mut self, info: &RecvInfo<'_>, payload: &(dyn std::any::Any + Send)) {
        bump(&self.counters.handler_panics);
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "non-string panic payload".into());
        if let Some(suppressed) = self.limit.allow(Instant::now()) {
            tracing::error!(
                subscription = %self.pattern,
                channel = info.channel,
                suppressed,
                "message handler panicked (caught, subscription continues): {what}"
            );
        }
    }
}

/// What a subscription does with each packet.
pub(crate) type Sink = Box<dyn FnMut(&RecvInfo<'_>, &[u8], &mut SinkCtx) + Send>;

/// The heap object whose address liblcm carries as `userdata`.
pub(crate) struct SubState {
    ctx: SinkCtx,
    sink: Sink,
}

impl SubState {
    pub(crate) fn new(
        pattern: &str,
        type_name: &'static str,
        counters: Arc<Counters>,
        sink: Sink,
    ) -> Self {
        Self {
            ctx: SinkCtx {
                counters,
                pattern: pattern.to_owned(),
                type_name,
                limit: RateLimit::new(LOG_INTERVAL),
            },
            sink,
        }
    }
}

/// The C callback for every subscription.
///
/// # Safety
/// `user` must be a live `SubState` created by `Box::into_raw` and not
/// otherwise accessed during the call; liblcm guarantees `rbuf` and
/// `channel` are valid for the call.
pub(crate) unsafe extern "C" fn trampoline(
    rbuf: *const ffi::lcm_recv_buf_t,
    channel: *const c_char,
    user: *mut c_void,
) {
    // The outer guard is the last line of defence (e.g. a panicking tracing
    // subscriber); user handlers are caught inside the sinks and counted.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if rbuf.is_null() || channel.is_null() || user.is_null() {
            return;
        }
        // SAFETY: see the function contract.
        let state = unsafe { &mut *(user as *mut SubState) };
        let rbuf = unsafe { &*rbuf };
        let data: &[u8] = if rbuf.data.is_null() || rbuf.data_size == 0 {
            &[]
        } else {
            // SAFETY: liblcm owns `data_size` bytes at `data` during the callback.
            unsafe { std::slice::from_raw_parts(rbuf.data as *const u8, rbuf.data_size as usize) }
        };
        // SAFETY: liblcm passes a NUL-terminated channel name.
        let channel_c = unsafe { CStr::from_ptr(channel) };
        let channel = String::from_utf8_lossy(channel_c.to_bytes());
        let info = RecvInfo {
            channel: &channel,
            recv_utime: rbuf.recv_utime,
            size: data.len(),
        };
        bump(&state.ctx.counters.received);
        (state.sink)(&info, data, &mut state.ctx);
    }));
}

/// Raw bytes to a user handler.
pub(crate) fn raw_sink<F>(mut handler: F) -> Sink
where
    F: FnMut(&RecvInfo<'_>, &[u8]) + Send + 'static,
{
    Box::new(
        move |info, data, ctx| match catch_unwind(AssertUnwindSafe(|| handler(info, data))) {
            Ok(()) => bump(&ctx.counters.delivered),
            Err(p) => ctx.handler_panicked(info, p.as_ref()),
        },
    )
}

/// Decode as `T`, then a user handler.
pub(crate) fn typed_sink<T, F>(mut handler: F) -> Sink
where
    T: Message + 'static,
    F: FnMut(&RecvInfo<'_>, T) + Send + 'static,
{
    Box::new(move |info, data, ctx| match T::decode(data) {
        Ok(msg) => match catch_unwind(AssertUnwindSafe(|| handler(info, msg))) {
            Ok(()) => bump(&ctx.counters.delivered),
            Err(p) => ctx.handler_panicked(info, p.as_ref()),
        },
        Err(e) => ctx.decode_failed(info, &e),
    })
}

/// Decode as `T`, then into a crossbeam channel per `delivery`.
pub(crate) fn channel_sink<T>(delivery: Delivery) -> (Sink, Receiver<Received<T>>)
where
    T: Message + Send + 'static,
{
    let (tx, rx) = match delivery {
        Delivery::Queue(n) => crossbeam_channel::bounded(n.max(1)),
        Delivery::KeepLatest => crossbeam_channel::bounded(1),
    };
    let evict = (delivery == Delivery::KeepLatest).then(|| rx.clone());
    let mut channel_cache = ChannelCache::default();
    let sink: Sink = Box::new(move |info, data, ctx| {
        let msg = match T::decode(data) {
            Ok(m) => m,
            Err(e) => return ctx.decode_failed(info, &e),
        };
        let item = Received {
            channel: channel_cache.get(info.channel),
            recv_utime: info.recv_utime,
            msg,
        };
        deliver(&tx, evict.as_ref(), item, &ctx.counters);
    });
    (sink, rx)
}

fn deliver<T>(tx: &Sender<T>, evict: Option<&Receiver<T>>, mut item: T, counters: &Counters) {
    loop {
        match tx.try_send(item) {
            Ok(()) => return bump(&counters.delivered),
            Err(TrySendError::Full(back)) => match evict {
                // Keep-latest: throw out the unread one and retry. The reader
                // may take it first; then the retry simply succeeds.
                Some(rx) => {
                    if rx.try_recv().is_ok() {
                        bump(&counters.replaced);
                    }
                    item = back;
                }
                None => return bump(&counters.dropped_queue_full),
            },
            // Cannot happen while we hold a receiver clone; a plain queue
            // whose receiver is gone just drops.
            Err(TrySendError::Disconnected(_)) => return bump(&counters.dropped_queue_full),
        }
    }
}

/// Reuses one `Arc<str>` while the channel name repeats.
#[derive(Default)]
struct ChannelCache(Option<Arc<str>>);

impl ChannelCache {
    fn get(&mut self, channel: &str) -> Arc<str> {
        match &self.0 {
            Some(c) if &**c == channel => c.clone(),
            _ => {
                let c: Arc<str> = Arc::from(channel);
                self.0 = Some(c.clone());
                c
            }
        }
    }
}
