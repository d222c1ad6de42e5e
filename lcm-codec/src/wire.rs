//! Big-endian primitive encoding per the LCM type specification: integers and
//! IEEE floats in network byte order, `boolean` as int8, `byte` as u8, strings
//! as int32 length (including the NUL) + bytes + NUL.

use crate::error::{DecodeError, EncodeError};

/// Appends LCM primitives to a byte vector. Encoding into a `Vec` cannot run
/// out of space, so only semantic checks (strings) can fail.
pub struct Encoder<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> Encoder<'a> {
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        Encoder { buf }
    }
    /// Bytes written to the underlying buffer so far (including anything it held before).
    pub fn len(&self) -> usize {
        self.buf.len()
    }
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }
    #[inline]
    pub fn put_i8(&mut self, v: i8) {
        self.buf.push(v as u8);
    }
    #[inline]
    pub fn put_u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    #[inline]
    pub fn put_bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    #[inline]
    pub fn put_i16(&mut self, v: i16) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    #[inline]
    pub fn put_i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    #[inline]
    pub fn put_i64(&mut self, v: i64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    #[inline]
    pub fn put_u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    #[inline]
    pub fn put_f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_bits().to_be_bytes());
    }
    #[inline]
    pub fn put_f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_be_bytes());
    }
    /// Raw bytes (a `byte[]` array).
    #[inline]
    pub fn put_bytes(&mut self, v: &[u8]) {
        self.buf.extend_from_slice(v);
    }
    /// A whole array of one primitive, reserved once.
    #[inline]
    pub fn put_i16_slice(&mut self, v: &[i16]) {
        self.buf.reserve(v.len() * 2);
        v.iter()
            .for_each(|x| self.buf.extend_from_slice(&x.to_be_bytes()));
    }
    #[inline]
    pub fn put_i32_slice(&mut self, v: &[i32]) {
        self.buf.reserve(v.len() * 4);
        v.iter()
            .for_each(|x| self.buf.extend_from_slice(&x.to_be_bytes()));
    }
    #[inline]
    pub fn put_i64_slice(&mut self, v: &[i64]) {
        self.buf.reserve(v.len() * 8);
        v.iter()
            .for_each(|x| self.buf.extend_from_slice(&x.to_be_bytes()));
    }
    #[inline]
    pub fn put_f32_slice(&mut self, v: &[f32]) {
        self.buf.reserve(v.len() * 4);
        v.iter()
            .for_each(|x| self.buf.extend_from_slice(&x.to_bits().to_be_bytes()));
    }
    #[inline]
    pub fn put_f64_slice(&mut self, v: &[f64]) {
        self.buf.reserve(v.len() * 8);
        v.iter()
            .for_each(|x| self.buf.extend_from_slice(&x.to_bits().to_be_bytes()));
    }
    /// An LCM string: int32 length counting the terminating NUL, bytes, NUL.
    pub fn put_string(&mut self, s: &str) -> Result<(), EncodeError> {
        let bytes = s.as_bytes();
        // `contains` on bytes is memchr; find the position only on error.
        if bytes.contains(&0) {
            let position = bytes.iter().position(|&b| b == 0).unwrap_or_default();
            return Err(EncodeError::NulInString { position });
        }
        let max = i32::MAX as usize - 1;
        if bytes.len() > max {
            return Err(EncodeError::StringTooLong {
                len: bytes.len(),
                max,
            });
        }
        self.buf.reserve(bytes.len() + 5);
        self.buf
            .extend_from_slice(&(bytes.len() as i32 + 1).to_be_bytes());
        self.buf.extend_from_slice(bytes);
        self.buf.push(0);
        Ok(())
    }
    /// Encoded size of an LCM string.
    #[inline]
    pub fn string_size(s: &str) -> usize {
        4 + s.len() + 1
    }
}

/// Reads LCM primitives from a byte slice, bounds-checked.
pub struct Decoder<'a> {
    buf: &'a [u8],
    pos: usize,
    depth: usize,
}

/// Nested structs deeper than this are rejected, so a self-referential type
/// fed hostile bytes cannot exhaust the stack.
pub const MAX_NESTING: usize = 64;

macro_rules! get_be {
    ($name:ident, $t:ty, $n:expr) => {
        #[inline]
        pub fn $name(&mut self) -> Result<$t, DecodeError> {
            let b = self.take($n)?;
            let mut a = [0u8; $n];
            a.copy_from_slice(b);
            Ok(<$t>::from_be_bytes(a))
        }
    };
}

/// Bulk readers for arrays of one numeric primitive: one bounds check for
/// the whole array instead of one per element.
macro_rules! get_array {
    ($vec:ident, $into:ident, $t:ty, $n:expr, $conv:expr) => {
        /// Read `count` elements (validate `count` with `check_count` first).
        #[inline]
        pub fn $vec(&mut self, count: usize) -> Result<Vec<$t>, DecodeError> {
            let bytes = self.take(count.checked_mul($n).unwrap_or(usize::MAX))?;
            Ok(bytes
                .chunks_exact($n)
                .map(|c| {
                    let mut a = [0u8; $n];
                    a.copy_from_slice(c);
                    $conv(a)
                })
                .collect())
        }
        /// Fill a fixed-size array.
        #[inline]
        pub fn $into(&mut self, out: &mut [$t]) -> Result<(), DecodeError> {
            let bytes = self.take(out.len() * $n)?;
            for (o, c) in out.iter_mut().zip(bytes.chunks_exact($n)) {
                let mut a = [0u8; $n];
                a.copy_from_slice(c);
                *o = $conv(a);
            }
            Ok(())
        }
    };
}

impl<'a> Decoder<'a> {
    get_array!(get_i16_vec, get_i16_into, i16, 2, i16::from_be_bytes);
    get_array!(get_i32_vec, get_i32_into, i32, 4, i32::from_be_bytes);
    get_array!(get_i64_vec, get_i64_into, i64, 8, i64::from_be_bytes);
    get_array!(get_f32_vec, get_f32_into, f32, 4, |a| f32::from_bits(
        u32::from_be_bytes(a)
    ));
    get_array!(get_f64_vec, get_f64_into, f64, 8, |a| f64::from_bits(
        u64::from_be_bytes(a)
    ));

    pub fn new(buf: &'a [u8]) -> Self {
        Decoder {
            buf,
            pos: 0,
            depth: 0,
        }
    }
    /// Enter a nested struct (generated code calls this around each one).
    #[inline]
    pub fn enter(&mut self) -> Result<(), DecodeError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(DecodeError::TooDeep {
                offset: self.pos,
                max: MAX_NESTING,
            });
        }
        Ok(())
    }
    /// Leave a nested struct.
    #[inline]
    pub fn leave(&mut self) {
        self.depth = self.depth.saturating_sub(1);
    }
    /// Current read offset.
    pub fn position(&self) -> usize {
        self.pos
    }
    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    /// Take `n` bytes or fail with `Truncated`.
    #[inline]
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.remaining() < n {
            return Err(DecodeError::Truncated {
                offset: self.pos,
                needed: n,
                available: self.remaining(),
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    get_be!(get_i16, i16, 2);
    get_be!(get_i32, i32, 4);
    get_be!(get_i64, i64, 8);
    get_be!(get_u64, u64, 8);
    #[inline]
    pub fn get_i8(&mut self) -> Result<i8, DecodeError> {
        Ok(self.take(1)?[0] as i8)
    }
    #[inline]
    pub fn get_u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }
    /// LCM booleans are int8; any non-zero value is true (as in liblcm's C code).
    #[inline]
    pub fn get_bool(&mut self) -> Result<bool, DecodeError> {
        Ok(self.take(1)?[0] != 0)
    }
    #[inline]
    pub fn get_f32(&mut self) -> Result<f32, DecodeError> {
        let b = self.take(4)?;
        Ok(f32::from_bits(u32::from_be_bytes([b[0], b[1], b[2], b[3]])))
    }
    #[inline]
    pub fn get_f64(&mut self) -> Result<f64, DecodeError> {
        let b = self.take(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_bits(u64::from_be_bytes(a)))
    }
    /// An LCM string; its length must be >= 1 and count a final NUL.
    pub fn get_string(&mut self) -> Result<String, DecodeError> {
        let at = self.pos;
        let len = self.get_i32()?;
        if len < 0 {
            return Err(DecodeError::NegativeLength {
                offset: at,
                value: len as i64,
            });
        }
        let len = len as usize;
        if len > self.remaining() {
            return Err(DecodeError::OversizedLength {
                offset: at,
                value: len as i64,
                available: self.remaining(),
            });
        }
        let start = self.pos;
        let b = self.take(len)?;
        match b.split_last() {
            // Fast path for the common case, one pass: bytes 1..=127.
            Some((0, text)) if text.iter().all(|&c| c.wrapping_sub(1) < 0x7f) => {
                // SAFETY: every byte is ASCII, and ASCII is valid UTF-8.
                Ok(unsafe { String::from_utf8_unchecked(text.to_vec()) })
            }
            Some((0, text)) if text.contains(&0) => Err(DecodeError::NulInString { offset: start }),
            Some((0, text)) => match std::str::from_utf8(text) {
                Ok(s) => Ok(s.to_owned()),
                Err(_) => Err(DecodeError::StringNotUtf8 { offset: start }),
            },
            _ => Err(DecodeError::StringNotTerminated { offset: start }),
        }
    }
    /// Validate an array length read from a length field: non-negative, and
    /// `count * min_elem_size` must fit in the remaining bytes (so a forged
    /// length cannot make us allocate). Elements are counted as at least one
    /// byte each.
    #[inline]
    pub fn check_count(
        &self,
        count: i64,
        min_elem_size: usize,
        field_offset: usize,
    ) -> Result<usize, DecodeError> {
        if count < 0 {
            return Err(DecodeError::NegativeLength {
                offset: field_offset,
                value: count,
            });
        }
        let per = min_elem_size.max(1) as u128;
        if (count as u128) * per > self.remaining() as u128 {
            return Err(DecodeError::OversizedLength {
                offset: field_offset,
                value: count,
                available: self.remaining(),
            });
        }
        Ok(count as usize)
    }
    /// Fail unless every byte was consumed.
    pub fn finish(&self) -> Result<(), DecodeError> {
        if self.remaining() != 0 {
            return Err(DecodeError::TrailingBytes {
                extra: self.remaining(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn string_layout_matches_spec() {
        let mut v = Vec::new();
        Encoder::new(&mut v).put_string("ab").unwrap();
        assert_eq!(v, [0, 0, 0, 3, b'a', b'b', 0]);
        let mut d = Decoder::new(&v);
        assert_eq!(d.get_string().unwrap(), "ab");
        d.finish().unwrap();
    }

    #[test]
    fn bad_strings_are_errors() {
        // length 0: no room for the NUL
        assert!(matches!(
            Decoder::new(&[0, 0, 0, 0]).get_string(),
            Err(DecodeError::StringNotTerminated { .. })
        ));
        // negative length
        assert!(matches!(
            Decoder::new(&[0xff, 0xff, 0xff, 0xfe]).get_string(),
            Err(DecodeError::NegativeLength { .. })
        ));
        // oversized length
        assert!(matches!(
            Decoder::new(&[0x7f, 0, 0, 0, b'a', 0]).get_string(),
            Err(DecodeError::OversizedLength { .. })
        ));
        // interior NUL: would not re-encode, so it is refused
        assert!(matches!(
            Decoder::new(&[0, 0, 0, 3, b'a', 0, 0]).get_string(),
            Err(DecodeError::NulInString { .. })
        ));
        // non-ASCII UTF-8 is fine, invalid UTF-8 is not
        let mut v = Vec::new();
        Encoder::new(&mut v).put_string("\u{b0}C").unwrap();
        assert_eq!(Decoder::new(&v).get_string().unwrap(), "\u{b0}C");
        assert!(matches!(
            Decoder::new(&[0, 0, 0, 2, 0xff, 0]).get_string(),
            Err(DecodeError::StringNotUtf8 { .. })
        ));
        // missing NUL
        assert!(matches!(
            Decoder::new(&[0, 0, 0, 2, b'a', b'b']).get_string(),
            Err(DecodeError::StringNotTerminated { .. })
        ));
        let mut v = Vec::new();
        assert!(Encoder::new(&mut v).put_string("a\0b").is_err());
    }

    #[test]
    fn primitives_are_big_endian() {
        let mut v = Vec::new();
        let mut e = Encoder::new(&mut v);
        e.put_i16(-2);
        e.put_i32(0x01020304);
        e.put_f64(1.0);
        e.put_bool(true);
        assert_eq!(v, [0xff, 0xfe, 1, 2, 3, 4, 0x3f, 0xf0, 0, 0, 0, 0, 0, 0, 1]);
        let mut d = Decoder::new(&v);
        assert_eq!(d.get_i16().unwrap(), -2);
        assert_eq!(d.get_i32().unwrap(), 0x01020304);
        assert_eq!(d.get_f64().unwrap(), 1.0);
        assert!(d.get_bool().unwrap());
        assert!(matches!(d.get_i8(), Err(DecodeError::Truncated { .. })));
    }

    #[test]
    fn bulk_arrays_match_scalar_reads() {
        let mut v = Vec::new();
        let mut e = Encoder::new(&mut v);
        e.put_f32_slice(&[1.5, -2.0]);
        e.put_f64(3.0);
        e.put_i16_slice(&[-1, 7]);
        let mut d = Decoder::new(&v);
        assert_eq!(d.get_f32_vec(2).unwrap(), [1.5, -2.0]);
        let mut a = [0.0f64; 1];
        d.get_f64_into(&mut a).unwrap();
        assert_eq!(a, [3.0]);
        assert_eq!(d.get_i16_vec(2).unwrap(), [-1, 7]);
        assert!(d.get_i32_vec(1).is_err());
        assert!(d.get_i32_vec(usize::MAX).is_err());
    }

    #[test]
    fn forged_counts_are_rejected() {
        let d = Decoder::new(&[0u8; 16]);
        assert_eq!(d.check_count(2, 8, 0).unwrap(), 2);
        assert!(d.check_count(3, 8, 0).is_err());
        assert!(d.check_count(-1, 8, 0).is_err());
        assert!(d.check_count(i64::MAX, 8, 0).is_err());
    }
}
