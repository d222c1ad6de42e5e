//! The lcm-logger event-log format, in Rust.
//!
//! Each event is, big-endian:
//! `u32 sync word 0xEDA1DA01 | i64 event number | i64 timestamp (µs since
//! the epoch) | i32 channel length | i32 data length | channel bytes | data`.
//! liblcm's reader accepts an event only if the next 4 bytes are another sync
//! word or the end of the file; [`LogReader`] does the same, so a wrong
//! length field is caught instead of silently shifting every later event.
//!
//! A log whose writer died ends mid-event: that is a [`LogError::Truncated`]
//! carrying the offset, after every complete event has been returned. With
//! [`Recovery::Resync`] a corrupt event is skipped by scanning for the next
//! sync word (counted in [`ReadStats`]).

use std::fs::File;
use std::io::{self, BufReader, BufWriter, ErrorKind, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Marks the start of every event.
pub const SYNC_WORD: u32 = 0xEDA1_DA01;
/// Sync word plus the four header fields.
pub const HEADER_LEN: u64 = 4 + 8 + 8 + 4 + 4;
/// liblcm's reader rejects channel lengths outside `1..1000`.
pub const MAX_LOG_CHANNEL_LEN: usize = 999;
/// liblcm's `LCM_MAX_MESSAGE_SIZE`; larger data lengths are corrupt.
pub const MAX_DATA_LEN: usize = 1 << 28;

/// One logged message.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Event {
    /// Position in the log as written (liblcm counts from 0).
    pub event_number: i64,
    /// Receive time, µs since the Unix epoch.
    pub timestamp_us: i64,
    pub channel: String,
    pub data: Vec<u8>,
}

/// Why a log could not be read or written.
#[derive(Debug, Error)]
pub enum LogError {
    #[error("{path}: {source}")]
    Open {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("log I/O at byte {offset}: {source}")]
    Io {
        offset: u64,
        #[source]
        source: io::Error,
    },
    /// The file ends inside an event (e.g. the logger was killed).
    #[error(
        "log truncated: the event at byte {offset} needs {needed} bytes, only {available} remain"
    )]
    Truncated {
        offset: u64,
        needed: u64,
        available: u64,
    },
    /// The bytes at `offset` are not a valid event.
    #[error("corrupt log at byte {offset}: {reason}")]
    Corrupt { offset: u64, reason: String },
    /// An event that cannot be represented in the format.
    #[error("cannot log on channel {channel:?}: {reason}")]
    InvalidEvent { channel: String, reason: String },
}

/// What the reader does with a corrupt event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Recovery {
    /// Stop with [`LogError::Corrupt`].
    #[default]
    Strict,
    /// Skip to the next sync word that starts a valid event, and go on.
    Resync,
}

/// What the reader skipped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadStats {
    pub events: u64,
    /// Times the reader had to search for a sync word.
    pub resyncs: u64,
    /// Bytes thrown away while searching.
    pub skipped_bytes: u64,
}

/// Reads events one by one from any seekable byte source.
pub struct LogReader<R> {
    src: BufReader<R>,
    pos: u64,
    len: u64,
    recovery: Recovery,
    stats: ReadStats,
    finished: bool,
}

impl LogReader<File> {
    /// Opens a log file.
    pub fn open(path: impl AsRef<Path>, recovery: Recovery) -> Result<Self, LogError> {
        let path = path.as_ref();
        let f = File::open(path).map_err(|source| LogError::Open {
            path: path.to_owned(),
            source,
        })?;
        Self::new(f, recovery)
    }
}

/// Outcome of trying to parse one event at the current position.
enum Attempt {
    Event,
    End,
    Bad(String),
}

impl<R: Read + Seek> LogReader<R> {
    pub fn new(mut src: R, recovery: Recovery) -> Result<Self, LogError> {
        let io = |source| LogError::Io { offset: 0, source };
        let len = src.seek(SeekFrom::End(0)).map_err(io)?;
        src.seek(SeekFrom::Start(0)).map_err(io)?;
        Ok(Self {
            src: BufReader::with_capacity(1 << 16, src),
            pos: 0,
            len,
            recovery,
            stats: ReadStats::default(),
            finished: false,
        })
    }

    pub fn stats(&self) -> ReadStats {
        self.stats
    }

    /// Byte offset of the next event.
    pub fn position(&self) -> u64 {
        self.pos
    }

    /// Reads the next event into `ev`, reusing its buffers. `Ok(false)` at
    /// the end of the log. After an error the reader is finished.
    pub fn read_into(&mut self, ev: &mut Event) -> Result<bool, LogError> {
        if self.finished {
            return Ok(false);
        }
        loop {
            let start = self.pos;
            match self.attempt(ev) {
                Ok(Attempt::Event) => {
                    self.stats.events += 1;
                    return Ok(true);
                }
                Ok(Attempt::End) => {
                    self.finished = true;
                    return Ok(false);
                }
                Ok(Attempt::Bad(reason)) => match self.recovery {
                    Recovery::Strict => {
                        self.finished = true;
                        return Err(LogError::Corrupt {
                            offset: start,
                            reason,
                        });
                    }
                    Recovery::Resync => {
                        tracing::warn!(offset = start, "skipping corrupt log data: {reason}");
                        if !self.resync_from(start + 1)? {
                            self.finished = true;
                            return Ok(false);
                        }
                    }
                },
                Err(e) => {
                    self.finished = true;
                    return Err(e);
                }
            }
        }
    }

    /// The next event, `Ok(None)` at the end.
    pub fn next_event(&mut self) -> Result<Option<Event>, LogError> {
        let mut ev = Event::default();
        Ok(self.read_into(&mut ev)?.then_some(ev))
    }

    fn attempt(&mut self, ev: &mut Event) -> Result<Attempt, LogError> {
        let start = self.pos;
        let remaining = self.len - start;
        if remaining == 0 {
            return Ok(Attempt::End);
        }
        if remaining < 4 {
            return self.truncated(start, HEADER_LEN, remaining);
        }
        let mut hdr = [0u8; HEADER_LEN as usize];
        let have = remaining.min(HEADER_LEN) as usize;
        self.read_exact_at(start, &mut hdr[..have])?;
        let sync = u32::from_be_bytes(hdr[0..4].try_into().expect("4 bytes"));
        if sync != SYNC_WORD {
            return Ok(Attempt::Bad(format!(
                "expected sync word {SYNC_WORD:#010x}, found {sync:#010x}"
            )));
        }
        if (have as u64) < HEADER_LEN {
            return self.truncated(start, HEADER_LEN, remaining);
        }
        let event_number = i64::from_be_bytes(hdr[4..12].try_into().expect("8 bytes"));
        let timestamp_us = i64::from_be_bytes(hdr[12..20].try_into().expect("8 bytes"));
        let channel_len = i32::from_be_bytes(hdr[20..24].try_into().expect("4 bytes"));
        let data_len = i32::from_be_bytes(hdr[24..28].try_into().expect("4 bytes"));
        if channel_len <= 0 || channel_len as usize > MAX_LOG_CHANNEL_LEN {
            return Ok(Attempt::Bad(format!(
                "channel length {channel_len} is not in 1..=999"
            )));
        }
        if data_len < 0 || data_len as usize > MAX_DATA_LEN {
            return Ok(Attempt::Bad(format!(
                "data length {data_len} is not in 0..=2^28"
            )));
        }
        let body = channel_len as u64 + data_len as u64;
        let needed = HEADER_LEN + body;
        if needed > remaining {
            // A short tail, unless a later sync word shows the lengths lie.
            if self.recovery == Recovery::Resync && self.find_sync(start + 1)?.is_some() {
                return Ok(Attempt::Bad(format!(
                    "lengths ({channel_len}, {data_len}) run past the end, but more events follow"
                )));
            }
            return self.truncated(start, needed, remaining);
        }
        // Check what follows before allocating: another event or the end.
        let next = start + needed;
        if next < self.len {
            let mut follow = [0u8; 4];
            let n = (self.len - next).min(4) as usize;
            self.read_exact_at(next, &mut follow[..n])?;
            if n == 4 && u32::from_be_bytes(follow) != SYNC_WORD {
                // Strict (like liblcm): reject. Resync: the lengths are only
                // suspect if a sync word lies inside the claimed event, i.e.
                // it swallowed the next one; otherwise garbage follows a good
                // event, and the next read resyncs past it.
                let swallowed = match self.recovery {
                    Recovery::Strict => true,
                    Recovery::Resync => self.find_sync(start + 4)?.is_some_and(|p| p < next),
                };
                if swallowed {
                    return Ok(Attempt::Bad(format!(
                        "event (channel {channel_len} B, data {data_len} B) is not followed by a sync word"
                    )));
                }
            }
        }
        let mut channel = std::mem::take(&mut ev.channel).into_bytes();
        channel.resize(channel_len as usize, 0);
        self.read_exact_at(start + HEADER_LEN, &mut channel)?;
        let channel = match String::from_utf8(channel) {
            Ok(c) => c,
            Err(_) => return Ok(Attempt::Bad("channel name is not UTF-8".into())),
        };
        ev.data.resize(data_len as usize, 0);
        let data_at = start + HEADER_LEN + channel_len as u64;
        let mut data = std::mem::take(&mut ev.data);
        self.read_exact_at(data_at, &mut data)?;
        *ev = Event {
            event_number,
            timestamp_us,
            channel,
            data,
        };
        self.pos = next;
        Ok(Attempt::Event)
    }

    fn truncated(&mut self, offset: u64, needed: u64, available: u64) -> Result<Attempt, LogError> {
        Err(LogError::Truncated {
            offset,
            needed,
            available,
        })
    }

    /// Moves to the next sync word at or after `from`; false if none.
    fn resync_from(&mut self, from: u64) -> Result<bool, LogError> {
        self.stats.resyncs += 1;
        let found = self.find_sync(from)?;
        let to = found.unwrap_or(self.len);
        self.stats.skipped_bytes += to - self.pos;
        self.pos = to;
        Ok(found.is_some())
    }

    /// Offset of the first sync word starting at or after `from`.
    fn find_sync(&mut self, from: u64) -> Result<Option<u64>, LogError> {
        self.seek(from)?;
        let mut window: u32 = 0;
        let mut off = from;
        let mut buf = [0u8; 8192];
        let mut filled = 0u64;
        while off < self.len {
            let n = self.src.read(&mut buf).map_err(|source| LogError::Io {
                offset: off,
                source,
            })?;
            if n == 0 {
                break;
            }
            for (i, b) in buf[..n].iter().enumerate() {
                window = (window << 8) | u32::from(*b);
                filled += 1;
                if filled >= 4 && window == SYNC_WORD {
                    return Ok(Some(off + i as u64 + 1 - 4));
                }
            }
            off += n as u64;
        }
        Ok(None)
    }

    fn seek(&mut self, to: u64) -> Result<(), LogError> {
        self.src
            .seek(SeekFrom::Start(to))
            .map_err(|source| LogError::Io { offset: to, source })?;
        Ok(())
    }

    fn read_exact_at(&mut self, at: u64, buf: &mut [u8]) -> Result<(), LogError> {
        // Sequential reads dominate: only seek when not already there.
        let here = self
            .src
            .stream_position()
            .map_err(|source| LogError::Io { offset: at, source })?;
        if here != at {
            self.src
                .seek_relative(at as i64 - here as i64)
                .map_err(|source| LogError::Io { offset: at, source })?;
        }
        self.src
            .read_exact(buf)
            .map_err(|source| match source.kind() {
                // The file shrank under us: report it as a truncation.
                ErrorKind::UnexpectedEof => LogError::Truncated {
                    offset: at,
                    needed: buf.len() as u64,
                    available: self.len.saturating_sub(at),
                },
                _ => LogError::Io { offset: at, source },
            })
    }
}

impl<R: Read + Seek> Iterator for LogReader<R> {
    type Item = Result<Event, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_event().transpose()
    }
}

/// Reads a whole log; the first error ends it.
pub fn read_log(path: impl AsRef<Path>, recovery: Recovery) -> Result<Vec<Event>, LogError> {
    LogReader::open(path, recovery)?.collect()
}

/// Appends events in lcm-logger's format, numbering them from 0.
pub struct LogWriter<W: Write> {
    out: BufWriter<W>,
    next_event: i64,
    offset: u64,
}

impl LogWriter<File> {
    /// Creates (or truncates) a log file.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, LogError> {
        let path = path.as_ref();
        let f = File::create(path).map_err(|source| LogError::Open {
            path: path.to_owned(),
            source,
        })?;
        Ok(Self::new(f))
    }
}

impl<W: Write> LogWriter<W> {
    pub fn new(out: W) -> Self {
        Self {
            out: BufWriter::with_capacity(1 << 16, out),
            next_event: 0,
            offset: 0,
        }
    }

    /// Writes one event; returns its event number.
    pub fn write_event(
        &mut self,
        timestamp_us: i64,
        channel: &str,
        data: &[u8],
    ) -> Result<i64, LogError> {
        let invalid = |reason: &str| LogError::InvalidEvent {
            channel: channel.to_owned(),
            reason: reason.to_owned(),
        };
        if channel.is_empty() || channel.len() > MAX_LOG_CHANNEL_LEN {
            return Err(invalid("channel length must be 1..=999 bytes"));
        }
        if data.len() > MAX_DATA_LEN {
            return Err(invalid("data longer than liblcm's 2^28-byte limit"));
        }
        let n = self.next_event;
        let mut hdr = [0u8; HEADER_LEN as usize];
        hdr[0..4].copy_from_slice(&SYNC_WORD.to_be_bytes());
        hdr[4..12].copy_from_slice(&n.to_be_bytes());
        hdr[12..20].copy_from_slice(&timestamp_us.to_be_bytes());
        hdr[20..24].copy_from_slice(&(channel.len() as i32).to_be_bytes());
        hdr[24..28].copy_from_slice(&(data.len() as i32).to_be_bytes());
        let offset = self.offset;
        let io = |source| LogError::Io { offset, source };
        self.out.write_all(&hdr).map_err(io)?;
        self.out.write_all(channel.as_bytes()).map_err(io)?;
        self.out.write_all(data).map_err(io)?;
        self.offset += HEADER_LEN + channel.len() as u64 + data.len() as u64;
        self.next_event += 1;
        Ok(n)
    }

    /// Events written so far.
    pub fn events_written(&self) -> i64 {
        self.next_event
    }

    pub fn flush(&mut self) -> Result<(), LogError> {
        let offset = self.offset;
        self.out
            .flush()
            .map_err(|source| LogError::Io { offset, source })
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(self) -> Result<W, LogError> {
        let offset = self.offset;
        self.out.into_inner().map_err(|e| LogError::Io {
            offset,
            source: e.into_error(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn log_bytes(events: &[(i64, &str, &[u8])]) -> Vec<u8> {
        let mut w = LogWriter::new(Vec::new());
        for (t, c, d) in events {
            w.write_event(*t, c, d).unwrap();
        }
        w.finish().unwrap()
    }

    fn read(bytes: Vec<u8>, rec: Recovery) -> (Vec<Event>, Option<LogError>, ReadStats) {
        let mut r = LogReader::new(Cursor::new(bytes), rec).unwrap();
        let mut out = Vec::new();
        loop {
            match r.next_event() {
                Ok(Some(e)) => out.push(e),
                Ok(None) => return (out, None, r.stats()),
                Err(e) => return (out, Some(e), r.stats()),
            }
        }
    }

    #[test]
    fn header_layout_is_big_endian_per_format() {
        let b = log_bytes(&[(0x0102030405060708, "AB", &[9, 8, 7])]);
        assert_eq!(
            b,
            [
                0xED, 0xA1, 0xDA, 0x01, 0, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 0, 0, 2,
                0, 0, 0, 3, b'A', b'B', 9, 8, 7
            ]
        );
    }

    #[test]
    fn round_trip_numbers_events() {
        let b = log_bytes(&[(10, "A", b"x"), (20, "BB", b""), (30, "A", &[0u8; 70_000])]);
        let (ev, err, _) = read(b, Recovery::Strict);
        assert!(err.is_none());
        assert_eq!(ev.len(), 3);
        assert_eq!(
            ev.iter().map(|e| e.event_number).collect::<Vec<_>>(),
            [0, 1, 2]
        );
        assert_eq!(ev[1].channel, "BB");
        assert_eq!(ev[1].data, b"");
        assert_eq!(ev[2].data.len(), 70_000);
    }

    #[test]
    fn every_truncation_yields_the_complete_prefix_then_an_error() {
        let full = log_bytes(&[(1, "CH_A", b"hello"), (2, "CH_B", b"world!")]);
        let first_len = (HEADER_LEN + 4 + 5) as usize;
        for cut in 0..full.len() {
            let (ev, err, _) = read(full[..cut].to_vec(), Recovery::Strict);
            let complete = usize::from(cut >= first_len);
            assert_eq!(ev.len(), complete, "cut at {cut}");
            match (cut, err) {
                (0, None) => {}
                (c, None) => assert_eq!(c, first_len, "clean end only at an event boundary"),
                (_, Some(LogError::Truncated { offset, .. })) => {
                    assert_eq!(offset, if complete == 1 { first_len as u64 } else { 0 })
                }
                (_, Some(e)) => panic!("cut {cut}: unexpected {e}"),
            }
        }
    }

    #[test]
    fn corrupt_length_is_an_error_in_strict_and_skipped_in_resync() {
        let mut b = log_bytes(&[(1, "A", b"one"), (2, "B", b"two"), (3, "C", b"three")]);
        let second = (HEADER_LEN + 1 + 3) as usize;
        // Data length of event 2 off by 2: it would swallow event 3's sync word.
        b[second + 27] += 2;
        let (ev, err, _) = read(b.clone(), Recovery::Strict);
        assert_eq!(ev.len(), 1);
        assert!(matches!(err, Some(LogError::Corrupt { offset, .. }) if offset == second as u64));
        let (ev, err, stats) = read(b, Recovery::Resync);
        assert!(err.is_none(), "{err:?}");
        assert_eq!(
            ev.iter().map(|e| e.channel.as_str()).collect::<Vec<_>>(),
            ["A", "C"]
        );
        assert_eq!(stats.resyncs, 1);
        assert_eq!(stats.skipped_bytes, HEADER_LEN + 1 + 3);
    }

    #[test]
    fn garbage_between_events_is_skipped_in_resync() {
        let a = log_bytes(&[(1, "A", b"one")]);
        let c = log_bytes(&[(3, "C", b"three")]);
        let mut b = a.clone();
        b.extend_from_slice(&[0xED, 0xA1, 0x00, 0x13, 0x37]);
        b.extend_from_slice(&c);
        let (ev, err, stats) = read(b.clone(), Recovery::Resync);
        assert!(err.is_none());
        assert_eq!(ev.len(), 2);
        assert_eq!(stats.skipped_bytes, 5);
        let (ev, err, _) = read(b, Recovery::Strict);
        assert_eq!(ev.len(), 0, "event A is not followed by a sync word");
        assert!(matches!(err, Some(LogError::Corrupt { .. })));
    }

    #[test]
    fn huge_length_fields_do_not_allocate_or_panic() {
        let mut b = log_bytes(&[(1, "A", b"one")]);
        b[24..28].copy_from_slice(&i32::MAX.to_be_bytes());
        let (ev, err, _) = read(b.clone(), Recovery::Strict);
        assert!(ev.is_empty());
        assert!(matches!(err, Some(LogError::Corrupt { .. })), "{err:?}");
        b[24..28].copy_from_slice(&(1i32 << 20).to_be_bytes());
        let (_, err, _) = read(b, Recovery::Strict);
        assert!(matches!(err, Some(LogError::Truncated { .. })), "{err:?}");
    }

    #[test]
    fn random_bytes_never_panic() {
        // xorshift: deterministic pseudo-random input.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let base = log_bytes(&[(1, "A", b"one"), (2, "BB", b"two"), (3, "C", &[7u8; 300])]);
        for _ in 0..2000 {
            let mut b = base.clone();
            for _ in 0..(next() % 6) {
                let i = (next() as usize) % b.len();
                b[i] = next() as u8;
            }
            let cut = (next() as usize) % (b.len() + 1);
            b.truncate(cut);
            for rec in [Recovery::Strict, Recovery::Resync] {
                let (ev, _, _) = read(b.clone(), rec);
                assert!(ev.len() <= 3);
            }
        }
    }
}
