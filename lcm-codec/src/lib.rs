//! LCM wire codec runtime: the `Message` trait that generated types implement,
//! and big-endian primitive encoding per the LCM specification.
//!
//! The generator (`lcmgen`) emits code against this crate; the transport
//! (`lcm`) publishes and decodes through `Message`.

mod error;
mod wire;

pub use error::DecodeError;
pub use wire::{Decoder, Encoder};

/// A generated LCM type. `encode` writes the 8-byte fingerprint followed by
/// the fields; `decode` checks the fingerprint first.
pub trait Message: Sized {
    /// Fully qualified LCM type name, e.g. `bot_core.robot_state_t`.
    const TYPE_NAME: &'static str;
    /// The type's fingerprint (hash with nested types folded in), as lcm-gen computes it.
    const FINGERPRINT: u64;

    /// Number of bytes `encode` will produce, fingerprint included.
    fn encoded_size(&self) -> usize {
        8 + self.body_size()
    }
    /// Size of the fields alone.
    fn body_size(&self) -> usize;
    /// Append the fields (no fingerprint) to `enc`.
    fn encode_body(&self, enc: &mut Encoder<'_>);
    /// Read the fields (no fingerprint) from `dec`.
    fn decode_body(dec: &mut Decoder<'_>) -> Result<Self, DecodeError>;

    /// Full encoding: fingerprint then fields.
    fn encode(&self) -> Vec<u8> {
        let mut buf = Vec::with_capacity(self.encoded_size());
        self.encode_into(&mut buf);
        buf
    }
    /// Full encoding appended to `buf` (reuse `buf` to avoid allocation).
    fn encode_into(&self, buf: &mut Vec<u8>) {
        let mut enc = Encoder::new(buf);
        enc.put_u64(Self::FINGERPRINT);
        self.encode_body(&mut enc);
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
