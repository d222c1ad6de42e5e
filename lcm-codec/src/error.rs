//! Errors of the LCM wire codec. Decoding external bytes never panics; every
//! failure says what was being read and where.

use thiserror::Error;

/// Why a byte buffer is not a valid encoding of the expected type.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    /// The 8-byte fingerprint does not belong to the expected type.
    #[error(
        "fingerprint mismatch for {type_name}: expected {expected:#018x}, found {found:#018x}"
    )]
    Fingerprint {
        type_name: &'static str,
        expected: u64,
        found: u64,
    },
    /// The buffer ended while reading.
    #[error("truncated message: needed {needed} bytes at offset {offset}, only {available} left")]
    Truncated {
        offset: usize,
        needed: usize,
        available: usize,
    },
    /// A length field (array size or string length) is negative.
    #[error("negative length {value} at offset {offset}")]
    NegativeLength { offset: usize, value: i64 },
    /// A length field promises more elements than the remaining bytes can hold.
    #[error("length {value} at offset {offset} exceeds the {available} bytes left")]
    OversizedLength {
        offset: usize,
        value: i64,
        available: usize,
    },
    /// An LCM string must end with a NUL byte that its length counts.
    #[error("string at offset {offset} is not NUL-terminated")]
    StringNotTerminated { offset: usize },
    /// A NUL inside a string (C readers would cut it there; we refuse it).
    #[error("string at offset {offset} contains a NUL byte before its end")]
    NulInString { offset: usize },
    /// LCM strings are bytes; Rust strings must be UTF-8.
    #[error("string at offset {offset} is not valid UTF-8")]
    StringNotUtf8 { offset: usize },
    /// Nested structs deeper than `max` (only self-referential types get there).
    #[error("structs nested deeper than {max} levels at offset {offset}")]
    TooDeep { offset: usize, max: usize },
    /// Bytes remain after the last field.
    #[error("{extra} trailing bytes after the message")]
    TrailingBytes { extra: usize },
}

/// Why a value cannot be encoded (the wire format would be inconsistent).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EncodeError {
    /// A variable-length array's Vec length disagrees with its length field.
    #[error("{type_name}.{field}: length field {length_field} = {declared} but the array has {actual} elements")]
    LengthMismatch {
        type_name: &'static str,
        field: &'static str,
        length_field: &'static str,
        declared: i64,
        actual: usize,
    },
    /// A string contains a NUL byte, which the wire format uses as terminator.
    #[error("string contains a NUL byte at {position}")]
    NulInString { position: usize },
    /// A string is longer than an int32 length field can describe.
    #[error("string of {len} bytes is too long for LCM (max {max})")]
    StringTooLong { len: usize, max: usize },
}
