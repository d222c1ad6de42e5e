//! The spy's state: per-channel statistics and the selection, fed one
//! message at a time. No sockets and no terminal here; tests feed it bytes
//! and timestamps directly.

use std::collections::{BTreeMap, VecDeque};

use lcmgen::TypeDb;
use serde::Serialize;
use serde_json::Value;

/// Live rates, bandwidth and jitter look back this far.
pub const LIVE_WINDOW_US: i64 = 2_000_000;

/// Running mean and variance (Welford), for inter-arrival intervals.
#[derive(Clone, Copy, Debug, Default)]
struct Running {
    n: u64,
    mean: f64,
    m2: f64,
    max: f64,
}

impl Running {
    fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.max = self.max.max(x);
    }

    fn std(&self) -> Option<f64> {
        (self.n >= 2).then(|| (self.m2 / (self.n - 1) as f64).sqrt())
    }
}

/// What the spy knows about one channel.
#[derive(Clone, Debug)]
pub struct ChannelStats {
    pub name: String,
    /// Fingerprint of the latest message (None if it was under 8 bytes).
    pub fingerprint: Option<u64>,
    /// Type of the latest message, if its fingerprint is in the type database.
    pub type_name: Option<String>,
    pub count: u64,
    pub bytes: u64,
    /// Known fingerprint, but the bytes did not decode as that type.
    pub undecodable: u64,
    /// Fingerprint not in the type database (or fewer than 8 bytes).
    pub unknown_type: u64,
    /// Times the fingerprint changed between messages (two types on one channel).
    pub type_changes: u64,
    pub first_us: i64,
    pub last_us: i64,
    intervals: Running,
    /// (receive time, size) of the messages within [`LIVE_WINDOW_US`].
    recent: VecDeque<(i64, usize)>,
    /// The latest message, for the field view.
    pub last_bytes: Vec<u8>,
    /// Why the latest message did not decode, if it did not.
    pub last_error: Option<String>,
}

impl ChannelStats {
    fn new(name: &str, t_us: i64) -> Self {
        ChannelStats {
            name: name.to_owned(),
            fingerprint: None,
            type_name: None,
            count: 0,
            bytes: 0,
            undecodable: 0,
            unknown_type: 0,
            type_changes: 0,
            first_us: t_us,
            last_us: t_us,
            intervals: Running::default(),
            recent: VecDeque::new(),
            last_bytes: Vec::new(),
            last_error: None,
        }
    }

    /// Mean rate over the whole capture, from first to last arrival.
    pub fn rate_hz(&self) -> Option<f64> {
        let span = (self.last_us - self.first_us) as f64 * 1e-6;
        (self.count >= 2 && span > 0.0).then(|| (self.count - 1) as f64 / span)
    }

    /// Mean bandwidth over the whole capture [bytes/s].
    pub fn bandwidth_bps(&self) -> Option<f64> {
        let span = (self.last_us - self.first_us) as f64 * 1e-6;
        // The first message's bytes arrived at the start of the span.
        (self.count >= 2 && span > 0.0)
            .then(|| (self.bytes - self.bytes / self.count) as f64 / span)
    }

    /// Standard deviation of inter-arrival intervals over the capture [s].
    pub fn jitter_s(&self) -> Option<f64> {
        self.intervals.std().map(|s| s * 1e-6)
    }

    /// Longest gap between two messages [s].
    pub fn max_gap_s(&self) -> Option<f64> {
        (self.intervals.n > 0).then_some(self.intervals.max * 1e-6)
    }

    /// (rate Hz, bandwidth B/s, jitter s) over the last [`LIVE_WINDOW_US`] before `now_us`.
    pub fn live(&self, now_us: i64) -> (f64, f64, Option<f64>) {
        let from = now_us - LIVE_WINDOW_US;
        let inside: Vec<&(i64, usize)> = self.recent.iter().filter(|(t, _)| *t >= from).collect();
        // A channel younger than the window is measured over its lifetime.
        let span = ((now_us - self.first_us.max(from)) as f64 * 1e-6).max(1e-3);
        let rate = inside.len() as f64 / span;
        let bw = inside.iter().map(|(_, s)| *s as f64).sum::<f64>() / span;
        let mut r = Running::default();
        for w in inside.windows(2) {
            r.push((w[1].0 - w[0].0) as f64);
        }
        (rate, bw, r.std().map(|s| s * 1e-6))
    }
}

/// The spy: type database, channels, selection.
pub struct SpyState {
    typedb: TypeDb,
    channels: BTreeMap<String, ChannelStats>,
    /// Index into the sorted channel list.
    pub selected: usize,
    /// Whether the field view of the selected channel is open.
    pub watching: bool,
    pub quit: bool,
    /// Time of the first message the spy saw.
    pub started_us: Option<i64>,
}

impl SpyState {
    pub fn new(typedb: TypeDb) -> Self {
        SpyState {
            typedb,
            channels: BTreeMap::new(),
            selected: 0,
            watching: false,
            quit: false,
            started_us: None,
        }
    }

    pub fn typedb(&self) -> &TypeDb {
        &self.typedb
    }

    /// Account for one message received at `t_us` (µs, any monotonic-ish clock).
    pub fn on_message(&mut self, channel: &str, t_us: i64, bytes: &[u8]) {
        self.started_us.get_or_insert(t_us);
        if !self.channels.contains_key(channel) {
            self.channels
                .insert(channel.to_owned(), ChannelStats::new(channel, t_us));
        }
        let Some(c) = self.channels.get_mut(channel) else {
            return;
        };
        if c.count > 0 {
            c.intervals.push((t_us - c.last_us) as f64);
        }
        c.count += 1;
        c.bytes += bytes.len() as u64;
        c.last_us = t_us;
        c.recent.push_back((t_us, bytes.len()));
        while c
            .recent
            .front()
            .is_some_and(|(t, _)| *t < t_us - LIVE_WINDOW_US)
        {
            c.recent.pop_front();
        }
        c.last_bytes.clear();
        c.last_bytes.extend_from_slice(bytes);

        let fp = bytes
            .get(..8)
            .map(|b| u64::from_be_bytes(b.try_into().unwrap_or([0; 8])));
        if c.count > 1 && fp != c.fingerprint {
            c.type_changes += 1;
        }
        c.fingerprint = fp;
        match fp.and_then(|fp| self.typedb.by_fingerprint(fp)) {
            None => {
                c.unknown_type += 1;
                c.type_name = None;
                c.last_error = Some(match fp {
                    None => format!("{} bytes: too short for a fingerprint", bytes.len()),
                    Some(fp) => format!("no known type has fingerprint {fp:#018x}"),
                });
            }
            Some(def) => {
                c.type_name = Some(def.name.full());
                match self.typedb.decode(bytes) {
                    Ok(_) => c.last_error = None,
                    Err(e) => {
                        c.undecodable += 1;
                        c.last_error = Some(e.to_string());
                    }
                }
            }
        }
    }

    pub fn channels(&self) -> impl Iterator<Item = &ChannelStats> {
        self.channels.values()
    }

    pub fn channel(&self, name: &str) -> Option<&ChannelStats> {
        self.channels.get(name)
    }

    pub fn len(&self) -> usize {
        self.channels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    pub fn select_next(&mut self) {
        if !self.channels.is_empty() {
            self.selected = (self.selected + 1).min(self.channels.len() - 1);
        }
    }

    pub fn select_prev(&mut self) {
        self.selected = self.selected.saturating_sub(1);
    }

    pub fn toggle_watch(&mut self) {
        self.watching = !self.watching && !self.channels.is_empty();
    }

    pub fn selected_channel(&self) -> Option<&ChannelStats> {
        self.channels
            .values()
            .nth(self.selected.min(self.channels.len().saturating_sub(1)))
    }

    /// The selected channel's latest message, decoded.
    pub fn selected_decoded(&self) -> Option<Result<Value, String>> {
        let c = self.selected_channel()?;
        Some(
            self.typedb
                .decode(&c.last_bytes)
                .map(|(_, v)| v)
                .map_err(|e| e.to_string()),
        )
    }

    /// A snapshot for scripts (`spy --once --json`).
    pub fn snapshot(&self, listened_s: f64) -> Snapshot {
        Snapshot {
            listened_s,
            channels: self
                .channels
                .values()
                .map(|c| ChannelSnapshot {
                    channel: c.name.clone(),
                    type_name: c.type_name.clone(),
                    fingerprint: c.fingerprint.map(|f| format!("{f:016x}")),
                    count: c.count,
                    rate_hz: c.rate_hz(),
                    bandwidth_bps: c.bandwidth_bps(),
                    jitter_ms: c.jitter_s().map(|s| s * 1e3),
                    max_gap_ms: c.max_gap_s().map(|s| s * 1e3),
                    bytes: c.bytes,
                    undecodable: c.undecodable,
                    unknown_type: c.unknown_type,
                    type_changes: c.type_changes,
                    last_error: c.last_error.clone(),
                })
                .collect(),
        }
    }
}

/// `spy --once --json` output.
#[derive(Clone, Debug, Serialize)]
pub struct Snapshot {
    pub listened_s: f64,
    pub channels: Vec<ChannelSnapshot>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ChannelSnapshot {
    pub channel: String,
    /// Full LCM type name, or null when the fingerprint is unknown.
    #[serde(rename = "type")]
    pub type_name: Option<String>,
    pub fingerprint: Option<String>,
    pub count: u64,
    pub rate_hz: Option<f64>,
    pub bandwidth_bps: Option<f64>,
    pub jitter_ms: Option<f64>,
    pub max_gap_ms: Option<f64>,
    pub bytes: u64,
    pub undecodable: u64,
    pub unknown_type: u64,
    pub type_changes: u64,
    pub last_error: Option<String>,
}

/// Flatten a decoded message into `path = value` lines for the field view.
/// Arrays longer than `max_items` show their first items and a count.
pub fn flatten_fields(v: &Value, max_items: usize) -> Vec<(String, String)> {
    fn walk(v: &Value, path: &mut String, max: usize, out: &mut Vec<(String, String)>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    let len = path.len();
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(k);
                    walk(x, path, max, out);
                    path.truncate(len);
                }
            }
            Value::Array(a) if a.iter().all(|x| !x.is_object() && !x.is_array()) => {
                let shown: Vec<String> = a.iter().take(max).map(scalar).collect();
                let more = if a.len() > max {
                    format!(", ... ({} items)", a.len())
                } else {
                    String::new()
                };
                out.push((path.clone(), format!("[{}{more}]", shown.join(", "))));
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate().take(max) {
                    let len = path.len();
                    path.push_str(&format!("[{i}]"));
                    walk(x, path, max, out);
                    path.truncate(len);
                }
                if a.len() > max {
                    out.push((format!("{path}[..]"), format!("{} items", a.len())));
                }
            }
            _ => out.push((path.clone(), scalar(v))),
        }
    }
    fn scalar(v: &Value) -> String {
        match v {
            Value::Number(n) => match n.as_f64() {
                Some(f) if n.is_f64() => format!("{f:.6}"),
                _ => n.to_string(),
            },
            Value::Null => "NaN".into(),
            other => other.to_string(),
        }
    }
    let mut out = Vec::new();
    walk(v, &mut String::new(), max_items, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcmgen::Schema;

    const POINT: &str = "package probe; struct point_t { double x; double y; }";

    fn db() -> TypeDb {
        TypeDb::new(Schema::from_sources(&[("point.lcm", POINT)]).unwrap())
    }

    #[test]
    fn rates_types_and_counts_from_fed_messages() {
        let db = db();
        let fp = db.fingerprint("probe.point_t").unwrap();
        let mut good = fp.to_be_bytes().to_vec();
        good.extend_from_slice(&1.5f64.to_be_bytes());
        good.extend_from_slice(&(-2.0f64).to_be_bytes());
        let mut s = SpyState::new(db);
        // 100 Hz for 1 s, with one message cut short.
        for k in 0..=100 {
            let bytes = if k == 50 { &good[..12] } else { &good[..] };
            s.on_message("P", 1_000_000 + k * 10_000, bytes);
        }
        // 10 Hz of bytes with no known type.
        for k in 0..=10 {
            s.on_message(
                "JUNK",
                1_000_000 + k * 100_000,
                &[1, 2, 3, 4, 5, 6, 7, 8, 9],
            );
        }
        let snap = s.snapshot(1.0);
        let p = &snap.channels[1];
        assert_eq!(p.channel, "P");
        assert_eq!(p.type_name.as_deref(), Some("probe.point_t"));
        assert_eq!(p.count, 101);
        assert!((p.rate_hz.unwrap() - 100.0).abs() < 1e-9);
        assert!(p.jitter_ms.unwrap() < 1e-9);
        assert_eq!(p.undecodable, 1);
        assert_eq!(p.unknown_type, 0);
        let j = &snap.channels[0];
        assert_eq!(j.type_name, None);
        assert_eq!(j.unknown_type, 11);
        assert!((j.rate_hz.unwrap() - 10.0).abs() < 1e-9);
        assert!((j.bandwidth_bps.unwrap() - 90.0).abs() < 1e-9);

        // At 3 s the 2 s window holds the whole second of traffic and one of silence.
        let (rate, _, _) = s.channel("P").unwrap().live(3_000_000);
        assert!(
            (rate - 50.5).abs() < 1e-9,
            "live rate over the last 2 s: {rate}"
        );
        let (rate, _, _) = s.channel("P").unwrap().live(10_000_000);
        assert_eq!(rate, 0.0, "a silent channel's live rate decays to zero");

        s.selected = 1;
        let v = s.selected_decoded().unwrap().unwrap();
        let f = flatten_fields(&v, 4);
        assert_eq!(f[0], ("x".to_string(), "1.500000".to_string()));
    }

    #[test]
    fn selection_stays_in_range() {
        let mut s = SpyState::new(db());
        s.select_next();
        s.toggle_watch();
        assert!(!s.watching, "nothing to watch yet");
        s.on_message("A", 0, &[0; 8]);
        s.on_message("B", 0, &[0; 8]);
        s.select_next();
        s.select_next();
        assert_eq!(s.selected_channel().unwrap().name, "B");
        s.select_prev();
        s.select_prev();
        assert_eq!(s.selected_channel().unwrap().name, "A");
    }
}
