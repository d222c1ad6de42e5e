//! The safe handle over `lcm_t`: create, publish, subscribe, handle.
//!
//! # Threads (`Send`, `Sync`)
//! liblcm documents every `lcm_*` function as internally synchronised. Its
//! udpm provider reads the socket on a private thread that only queues
//! packets; user callbacks run only inside `lcm_handle`, on the thread that
//! calls it. Hence:
//! - [`Lcm`] is `Send` but not `Sync`: handling and (un)subscribing take
//!   `&mut self`, so callbacks never run concurrently with each other or
//!   with an unsubscribe freeing their state, and handlers need `Send`
//!   (they run on whichever thread owns the `Lcm`) but not `Sync`.
//! - [`Publisher`] is `Send + Sync + Clone`: publishing is thread-safe in
//!   liblcm's udpm provider; the file provider's publish is not locked, so a
//!   Rust mutex serialises publishes from all clones. A `Publisher` may
//!   publish while another thread runs `handle` on the `Lcm`.
//! - `lcm_destroy` runs when the last of the `Lcm` and its publishers is
//!   dropped; the `Lcm` unsubscribes everything first, so no callback can
//!   reach freed state.

use std::collections::HashMap;
use std::ffi::{c_void, CString};
use std::os::fd::{AsRawFd, RawFd};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crossbeam_channel::Receiver;
use lcm_codec::Message;

use crate::channel::{exact_pattern, validate_channel, validate_pattern};
use crate::error::{Error, Result};
use crate::ffi;
use crate::subscription::{
    channel_sink, raw_sink, trampoline, typed_sink, Counters, Delivery, Received, RecvInfo, Sink,
    SubState, SubscriptionStats,
};
use crate::url::{
    diagnose_create_failure, parse_udpm, parse_url, resolve_url, with_default_recv_buf,
};

/// Owner of the `lcm_t*`, shared by the `Lcm` and its publishers.
struct RawLcm {
    ptr: NonNull<ffi::lcm_t>,
    publish_lock: Mutex<()>,
}

// SAFETY: liblcm's functions are internally synchronised (lcm.h: "All LCM
// functions are internally synchronized and thread-safe"); the one provider
// whose publish is not (file://) is serialised by `publish_lock`. Callbacks
// are only ever invoked through `Lcm::handle*`, which needs `&mut Lcm`.
unsafe impl Send for RawLcm {}
unsafe impl Sync for RawLcm {}

impl Drop for RawLcm {
    fn drop(&mut self) {
        // SAFETY: the last reference; no subscription remains (Lcm::drop).
        unsafe { ffi::lcm_destroy(self.ptr.as_ptr()) }
    }
}

impl RawLcm {
    fn publish(&self, channel: &str, data: &[u8]) -> Result<()> {
        validate_channel(channel)?;
        let len = u32::try_from(data.len())
            .ok()
            .filter(|n| *n <= ffi::LCM_MAX_MESSAGE_SIZE)
            .ok_or_else(|| Error::Publish {
                channel: channel.to_owned(),
                len: data.len(),
            })?;
        let c_channel = CString::new(channel).expect("validated: no NUL");
        let _guard = self.publish_lock.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: valid lcm_t, NUL-terminated channel, `len` readable bytes.
        let rc = unsafe {
            ffi::lcm_publish(
                self.ptr.as_ptr(),
                c_channel.as_ptr(),
                data.as_ptr() as *const c_void,
                len,
            )
        };
        if rc == 0 {
            Ok(())
        } else {
            Err(Error::Publish {
                channel: channel.to_owned(),
                len: data.len(),
            })
        }
    }
}

thread_local! {
    /// Encoding scratch, so typed publishing in a loop does not allocate.
    static ENCODE_BUF: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
}

fn publish_typed<T: Message>(raw: &RawLcm, channel: &str, msg: &T) -> Result<()> {
    ENCODE_BUF.with(|cell| {
        // A re-entrant publish (from inside Drop of something?) gets a fresh buffer.
        let mut fallback = Vec::new();
        let mut borrowed = cell.try_borrow_mut();
        let buf = match borrowed.as_mut() {
            Ok(b) => &mut **b,
            Err(_) => &mut fallback,
        };
        buf.clear();
        msg.encode_into(buf).map_err(|source| Error::Encode {
            channel: channel.to_owned(),
            type_name: T::TYPE_NAME,
            source,
        })?;
        raw.publish(channel, buf)
    })
}

/// A cheap, clonable, thread-safe handle that can only publish.
#[derive(Clone)]
pub struct Publisher {
    raw: Arc<RawLcm>,
}

impl Publisher {
    /// Publishes bytes as they are.
    pub fn publish_raw(&self, channel: &str, data: &[u8]) -> Result<()> {
        self.raw.publish(channel, data)
    }

    /// Encodes `msg` (into a per-thread scratch buffer) and publishes it.
    pub fn publish<T: Message>(&self, channel: &str, msg: &T) -> Result<()> {
        publish_typed(&self.raw, channel, msg)
    }
}

/// Identifies one subscription of an [`Lcm`]; also reads its counters.
/// Dropping it does not unsubscribe (as in liblcm); call [`Lcm::unsubscribe`].
#[derive(Clone)]
pub struct Subscription {
    id: u64,
    pattern: Arc<str>,
    counters: Arc<Counters>,
}

impl Subscription {
    /// The regex handed to liblcm (an exact channel is escaped).
    pub fn pattern(&self) -> &str {
        &self.pattern
    }

    /// What has happened on this subscription so far.
    pub fn stats(&self) -> SubscriptionStats {
        self.counters.snapshot()
    }
}

impl std::fmt::Debug for Subscription {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Subscription")
            .field("id", &self.id)
            .field("pattern", &self.pattern)
            .field("stats", &self.stats())
            .finish()
    }
}

struct SubEntry {
    c_sub: NonNull<ffi::lcm_subscription_t>,
    state: *mut SubState,
}

/// Which channels a subscription matches.
#[derive(Debug, Clone, Copy)]
enum Match<'a> {
    Exact(&'a str),
    Regex(&'a str),
}

/// An LCM instance: publish, subscribe, and dispatch received messages.
pub struct Lcm {
    raw: Arc<RawLcm>,
    url: String,
    fileno: RawFd,
    subs: HashMap<u64, SubEntry>,
}

/// Subscription ids are unique in the process, so a `Subscription` of one
/// `Lcm` can never name another's.
static NEXT_SUBSCRIPTION_ID: AtomicU64 = AtomicU64::new(1);

// SAFETY: see the module docs. The `*mut SubState` are owned boxes whose
// sinks are `Send`; they are only touched by `handle*` and `unsubscribe`,
// which require `&mut self`.
unsafe impl Send for Lcm {}

impl Lcm {
    /// Opens LCM at `url`, or `$LCM_DEFAULT_URL`, or [`crate::DEFAULT_URL`].
    /// A `udpm://` URL without `recv_buf_size` gets
    /// [`crate::DEFAULT_RECV_BUF_SIZE`] (capped at `net.core.rmem_max`), so
    /// fragmented messages survive the burst of datagrams.
    ///
    /// For `udpm://` the receive side (socket, group membership, liblcm's
    /// self-test) is set up now, so a broken multicast set-up fails here with
    /// the cause and the fix rather than at the first `handle`.
    pub fn new(url: Option<&str>) -> Result<Self> {
        let url = with_default_recv_buf(&resolve_url(url));
        let parsed = parse_url(&url)?;
        let udpm = parse_udpm(&url)?.is_some();
        // A file:// log in write mode has no receive side.
        let mode_write = parsed
            .options
            .iter()
            .any(|(k, v)| k == "mode" && v.starts_with('w'));
        let c_url = CString::new(url.as_str()).map_err(|_| Error::InvalidUrl {
            url: url.clone(),
            reason: "contains a NUL byte".into(),
        })?;
        // SAFETY: NUL-terminated string; NULL return is handled.
        let ptr = unsafe { ffi::lcm_create(c_url.as_ptr()) };
        let ptr = NonNull::new(ptr).ok_or_else(|| diagnose_create_failure(&url, "lcm_create"))?;
        let raw = Arc::new(RawLcm {
            ptr,
            publish_lock: Mutex::new(()),
        });
        let fileno = if mode_write {
            -1
        } else {
            // SAFETY: valid lcm_t. For udpm this starts the receive thread and
            // runs liblcm's self-test; -1 means it failed.
            unsafe { ffi::lcm_get_fileno(raw.ptr.as_ptr()) }
        };
        if fileno < 0 && !mode_write {
            let stage = if udpm {
                "receive set-up (socket, multicast join, self-test)"
            } else {
                "lcm_get_fileno"
            };
            return Err(diagnose_create_failure(&url, stage));
        }
        Ok(Self {
            raw,
            url,
            fileno,
            subs: HashMap::new(),
        })
    }

    /// The URL in use, after defaults were applied (including `recv_buf_size`).
    pub fn url(&self) -> &str {
        &self.url
    }

    /// A publish-only handle for other threads.
    pub fn publisher(&self) -> Publisher {
        Publisher {
            raw: self.raw.clone(),
        }
    }

    /// Publishes bytes as they are.
    pub fn publish_raw(&self, channel: &str, data: &[u8]) -> Result<()> {
        self.raw.publish(channel, data)
    }

    /// Encodes `msg` (into a per-thread scratch buffer) and publishes it.
    pub fn publish<T: Message>(&self, channel: &str, msg: &T) -> Result<()> {
        publish_typed(&self.raw, channel, msg)
    }

    /// Calls `handler` with each message on `channel` decoded as `T`.
    /// Packets that do not decode are counted and logged, never delivered.
    pub fn subscribe<T, F>(&mut self, channel: &str, handler: F) -> Result<Subscription>
    where
        T: Message + 'static,
        F: FnMut(&RecvInfo<'_>, T) + Send + 'static,
    {
        self.add(
            Match::Exact(channel),
            T::TYPE_NAME,
            typed_sink::<T, F>(handler),
            None,
        )
    }

    /// Like [`Lcm::subscribe`] for every channel matching the regex
    /// `pattern` (GLib syntax, implicitly `^...$`). A broad pattern such as
    /// `.*` also matches liblcm's `LCM_SELF_TEST` packets, which then count
    /// as decode errors.
    pub fn subscribe_regex<T, F>(&mut self, pattern: &str, handler: F) -> Result<Subscription>
    where
        T: Message + 'static,
        F: FnMut(&RecvInfo<'_>, T) + Send + 'static,
    {
        self.add(
            Match::Regex(pattern),
            T::TYPE_NAME,
            typed_sink::<T, F>(handler),
            None,
        )
    }

    /// Raw bytes of each message on `channel`.
    pub fn subscribe_raw<F>(&mut self, channel: &str, handler: F) -> Result<Subscription>
    where
        F: FnMut(&RecvInfo<'_>, &[u8]) + Send + 'static,
    {
        self.add(Match::Exact(channel), "raw bytes", raw_sink(handler), None)
    }

    /// Raw bytes of each message on channels matching `pattern`.
    pub fn subscribe_raw_regex<F>(&mut self, pattern: &str, handler: F) -> Result<Subscription>
    where
        F: FnMut(&RecvInfo<'_>, &[u8]) + Send + 'static,
    {
        self.add(Match::Regex(pattern), "raw bytes", raw_sink(handler), None)
    }

    /// Decoded messages on `channel` into a crossbeam channel, queued or
    /// keep-latest per `delivery`. They arrive while some thread calls
    /// `handle*` on this `Lcm` (see [`crate::ReceiveThread`]).
    pub fn subscribe_channel<T>(
        &mut self,
        channel: &str,
        delivery: Delivery,
    ) -> Result<(Subscription, Receiver<Received<T>>)>
    where
        T: Message + Send + 'static,
    {
        let (sink, rx) = channel_sink::<T>(delivery);
        let sub = self.add(Match::Exact(channel), T::TYPE_NAME, sink, Some(delivery))?;
        Ok((sub, rx))
    }

    /// [`Lcm::subscribe_channel`] for channels matching `pattern`.
    pub fn subscribe_channel_regex<T>(
        &mut self,
        pattern: &str,
        delivery: Delivery,
    ) -> Result<(Subscription, Receiver<Received<T>>)>
    where
        T: Message + Send + 'static,
    {
        let (sink, rx) = channel_sink::<T>(delivery);
        let sub = self.add(Match::Regex(pattern), T::TYPE_NAME, sink, Some(delivery))?;
        Ok((sub, rx))
    }

    /// Sets liblcm's queue limit for one subscription (messages received but
    /// not yet dispatched by `handle`; default 30, 0 = unbounded). When the
    /// limit is hit liblcm drops the *newest* message, so a keep-latest
    /// subscription (unbounded by default) should not be limited.
    pub fn set_queue_capacity(&mut self, sub: &Subscription, capacity: usize) -> Result<()> {
        let entry = self
            .subs
            .get(&sub.id)
            .ok_or(Error::UnknownSubscription(sub.id))?;
        let n = i32::try_from(capacity).unwrap_or(i32::MAX);
        // SAFETY: a live subscription of this lcm_t.
        unsafe { ffi::lcm_subscription_set_queue_capacity(entry.c_sub.as_ptr(), n) };
        Ok(())
    }

    fn add(
        &mut self,
        what: Match<'_>,
        type_name: &'static str,
        sink: Sink,
        delivery: Option<Delivery>,
    ) -> Result<Subscription> {
        let pattern = match what {
            Match::Exact(ch) => {
                validate_channel(ch)?;
                exact_pattern(ch)
            }
            Match::Regex(p) => {
                validate_pattern(p)?;
                p.to_owned()
            }
        };
        let c_pattern = CString::new(pattern.as_str()).expect("validated: no NUL");
        let counters = Arc::new(Counters::default());
        let state = Box::into_raw(Box::new(SubState::new(
            &pattern,
            type_name,
            counters.clone(),
            sink,
        )));
        // SAFETY: valid lcm_t; `state` stays alive until lcm_unsubscribe.
        let c_sub = unsafe {
            ffi::lcm_subscribe(
                self.raw.ptr.as_ptr(),
                c_pattern.as_ptr(),
                Some(trampoline),
                state as *mut c_void,
            )
        };
        let Some(c_sub) = NonNull::new(c_sub) else {
            // SAFETY: liblcm did not keep the pointer.
            drop(unsafe { Box::from_raw(state) });
            return Err(Error::Subscribe {
                pattern,
                reason: "liblcm rejected it (invalid GLib regex, or the receive side is down)"
                    .into(),
            });
        };
        if delivery == Some(Delivery::KeepLatest) {
            // liblcm's full queue drops the newest; unbounded here means every
            // message reaches our sink, which keeps only the newest.
            // SAFETY: the subscription just created.
            unsafe { ffi::lcm_subscription_set_queue_capacity(c_sub.as_ptr(), 0) };
        }
        let id = NEXT_SUBSCRIPTION_ID.fetch_add(1, Ordering::Relaxed);
        self.subs.insert(id, SubEntry { c_sub, state });
        Ok(Subscription {
            id,
            pattern: pattern.into(),
            counters,
        })
    }

    /// Removes a subscription; its handler will not run again.
    pub fn unsubscribe(&mut self, sub: &Subscription) -> Result<()> {
        let entry = self
            .subs
            .remove(&sub.id)
            .ok_or(Error::UnknownSubscription(sub.id))?;
        self.release(entry);
        Ok(())
    }

    fn release(&mut self, entry: SubEntry) {
        // SAFETY: a live subscription of this lcm_t; we are not inside
        // lcm_handle (that needs &mut self), so liblcm frees it right away and
        // never calls the trampoline with `state` again.
        unsafe {
            ffi::lcm_unsubscribe(self.raw.ptr.as_ptr(), entry.c_sub.as_ptr());
            drop(Box::from_raw(entry.state));
        }
    }

    /// The descriptor that becomes readable when a message is waiting; for
    /// `poll`/`epoll` loops. Then call [`Lcm::handle_timeout`] with zero.
    pub fn fileno(&self) -> RawFd {
        self.fileno
    }

    /// Blocks until one message is dispatched to its handlers.
    pub fn handle(&mut self) -> Result<()> {
        self.require_receive()?;
        // SAFETY: valid lcm_t, not re-entrant (&mut self).
        let rc = unsafe { ffi::lcm_handle(self.raw.ptr.as_ptr()) };
        if rc == 0 {
            Ok(())
        } else {
            Err(Error::Handle {
                detail: String::new(),
            })
        }
    }

    /// Waits up to `timeout` for a message and dispatches it. `Ok(true)` if
    /// one was handled, `Ok(false)` on timeout. Sub-millisecond timeouts are
    /// honoured (ppoll), unlike `lcm_handle_timeout`.
    pub fn handle_timeout(&mut self, timeout: Duration) -> Result<bool> {
        self.require_receive()?;
        if !self.wait_readable(timeout)? {
            return Ok(false);
        }
        self.handle()?;
        Ok(true)
    }

    /// Dispatches every message already waiting, without blocking; returns
    /// how many. Stops after [`MAX_DRAIN`] so a flood cannot hold the caller.
    pub fn handle_pending(&mut self) -> Result<usize> {
        let mut n = 0;
        while n < MAX_DRAIN && self.handle_timeout(Duration::ZERO)? {
            n += 1;
        }
        Ok(n)
    }

    fn require_receive(&self) -> Result<()> {
        if self.fileno < 0 {
            return Err(Error::Handle {
                detail: format!(": {} has no receive side (write-mode log)", self.url),
            });
        }
        Ok(())
    }

    fn wait_readable(&self, timeout: Duration) -> Result<bool> {
        let mut pfd = libc::pollfd {
            fd: self.fileno,
            events: libc::POLLIN,
            revents: 0,
        };
        let ts = libc::timespec {
            tv_sec: timeout.as_secs().min(i32::MAX as u64) as libc::time_t,
            tv_nsec: timeout.subsec_nanos() as libc::c_long,
        };
        loop {
            // SAFETY: one valid pollfd, a valid timespec, no signal mask change.
            let rc = unsafe { libc::ppoll(&mut pfd, 1, &ts, std::ptr::null()) };
            if rc >= 0 {
                return Ok(rc > 0 && pfd.revents & libc::POLLIN != 0);
            }
            let err = std::io::Error::last_os_error();
            if err.kind() != std::io::ErrorKind::Interrupted {
                return Err(Error::Poll(err));
            }
        }
    }
}

/// Upper bound on messages one [`Lcm::handle_pending`] call dispatches.
pub const MAX_DRAIN: usize = 65_536;

impl AsRawFd for Lcm {
    fn as_raw_fd(&self) -> RawFd {
        self.fileno
    }
}

impl Drop for Lcm {
    fn drop(&mut self) {
        // Unsubscribe ourselves: lcm_destroy's own loop skips entries, and
        // publishers may keep the lcm_t alive after us.
        for (_, entry) in std::mem::take(&mut self.subs) {
            self.release(entry);
        }
    }
}

impl std::fmt::Debug for Lcm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lcm")
            .field("url", &self.url)
            .field("fileno", &self.fileno)
            .field("subscriptions", &self.subs.len())
            .finish()
    }
}
