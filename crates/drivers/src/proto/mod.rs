//! Sans-io codecs: `no_std`, no allocation, no I/O.
//!
//! Each codec encodes into a buffer the caller owns and returns the number
//! of bytes written, and decodes from bytes the caller feeds it. Stream
//! decoders ([`ft300::StreamDecoder`], [`modbus::ReplyDecoder`],
//! [`slcan::Decoder`], [`rtde::Decoder`]) keep a fixed-size buffer, skip
//! garbage until the next valid frame (resynchronisation) and count what
//! they skipped; datagram codecs ([`netft`]) check each datagram whole.

pub mod buffer;
pub mod canopen;
pub mod cia402;
pub mod ft300;
pub mod modbus;
pub mod netft;
pub mod rtde;
pub mod slcan;
mod wire;

use crate::error::{Error, ErrorKind, Result};

/// Copy `bytes` to the front of `out`, or fail with
/// [`ErrorKind::BufferTooSmall`].
pub(crate) fn put(out: &mut [u8], bytes: &[u8], context: &'static str) -> Result<usize> {
    let dst = out
        .get_mut(..bytes.len())
        .ok_or(Error::new(ErrorKind::BufferTooSmall, context))?;
    dst.copy_from_slice(bytes);
    Ok(bytes.len())
}
