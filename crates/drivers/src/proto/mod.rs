//! Sans-io codecs: `no_std`, no allocation, no I/O.
//!
//! Each codec encodes into a buffer the caller owns and returns the number
//! of bytes written, and decodes from bytes the caller feeds it. Stream
//! decoders ([`ft300::StreamDecoder`], [`modbus::ReplyDecoder`],
//! [`slcan::Decoder`], [`rtde::Decoder`]) keep a fixed-size buffer, skip
//! garbage until the next valid frame (resynchronisation) and count what
//! they skipped; datagram codecs ([`netft`]) check each datagram whole.
//!
//! No index here can panic, whatever the input: outside the tests,
//! `clippy::indexing_slicing`, `unwrap_used`, `expect_used` and `panic` are
//! denied. A fixed field is read through `wire`'s bounds-checked readers
//! or `first_chunk` / `split_first_chunk`, a frame written through its
//! `Writer`, and a frame too short for what its header says is a codec
//! error, never an index out of bounds.
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic
    )
)]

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
