//! LCM wire codec runtime: the `Message` trait that generated types implement,
//! and big-endian primitive encoding per the LCM specification.
//!
//! The generator (`lcmgen`) emits code against this crate; the transport
//! (`lcm`) publishes and decodes through `Message`.

mod error;
mod wire;

pub use error::{DecodeError, EncodeError};
pub use wire::{Decoder, Encoder, MAX_NESTING};

/// A generated LCM type. `encode` writes the 8-byte fingerprint followed by
/// the fields; `decode` checks the fingerprint first.
pub trait Message: Sized {
    /// Fully qualified LCM type name, e.g. `bot_core.robot_state_t`.
    const TYPE_NAME: &'static str;
    /// The type's fingerprint (base hash with nested types folded in), as lcm-gen computes it.
    const FINGERPRINT: u64;
    /// Smallest possible encoded size of the fields (all variable arrays empty);
    /// used to reject forged array lengths before allocating.
    const MIN_BODY_SIZE: usize;

    /// Number of bytes `encode` will produce, fingerprint included.
    fn encoded_size(&self) -> usize {
        8 + self.body_size()
    }
    /// Size of the fields alone.
    fn body_size(&self) -> usize;
    /// Append the fields (no fingerprint) to `enc`. Fails when a variable
    /// array's length field disagrees with its Vec, or a string holds a NUL.
    fn encode_body(&self, enc: &mut Encoder<'_>) -> Result<(), EncodeError>;
    /// Read the fields (no fingerprint) from `dec`.
    fn decode_body(dec: &mut Decoder<'_>) -> Result<Self, DecodeError>;

    /// Full encoding: fingerprint then fields.
    fn encode(&self) -> Result<Vec<u8>, EncodeError> {
        let mut buf = Vec::new();
        self.encode_into(&mut buf)?;
        Ok(buf)
    }
    /// Full encoding appended to `buf` (clear and reuse `buf` to avoid
    /// allocation). On error `buf` is restored to its previous length.
    fn encode_into(&self, buf: &mut Vec<u8>) -> Result<(), EncodeError> {
        let start = buf.len();
        buf.reserve(self.encoded_size());
        let mut enc = Encoder::new(buf);
        enc.put_u64(Self::FINGERPRINT);
        let res = self.encode_body(&mut enc);
        if res.is_err() {
            buf.truncate(start);
        }
        res
    }
    /// Full decoding; the whole buffer must be consumed.
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut dec = Decoder::new(bytes);
        let fp = dec.get_u64()?;
        if fp != Self::FINGERPRINT {
            return Err(DecodeError::Fingerprint {
                type_name: Self::TYPE_NAME,
                expected: Self::FINGERPRINT,
                found: fp,
            });
        }
        let msg = Self::decode_body(&mut dec)?;
        dec.finish()?;
        Ok(msg)
    }
}

/// Static description of one generated type, so tools and tests can walk
/// every type of a generated crate (see `lcmtypes::ALL_TYPES`).
#[derive(Clone, Copy)]
pub struct TypeInfo {
    /// Fully qualified LCM name.
    pub name: &'static str,
    pub fingerprint: u64,
    /// Decode a full message (fingerprint included) and re-encode it.
    pub decode_reencode: fn(&[u8]) -> Result<Vec<u8>, DecodeError>,
    /// Encoding of the default value.
    pub encode_default: fn() -> Vec<u8>,
}

impl std::fmt::Debug for TypeInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TypeInfo")
            .field("name", &self.name)
            .field("fingerprint", &format_args!("{:#018x}", self.fingerprint))
            .finish()
    }
}

/// Helper for `TypeInfo::decode_reencode`: decode then encode `T`. A decoded
/// message always re-encodes (its lengths are consistent by construction).
pub fn decode_reencode<T: Message>(bytes: &[u8]) -> Result<Vec<u8>, DecodeError> {
    let m = T::decode(bytes)?;
    Ok(m.encode().unwrap_or_default())
}

/// Helper for `TypeInfo::encode_default`.
pub fn encode_default<T: Message + Default>() -> Vec<u8> {
    T::default().encode().unwrap_or_default()
}
