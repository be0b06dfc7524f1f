//! Bounds-checked access to the bytes of a frame, for the codecs.
//!
//! The codecs take no index that can panic (`clippy::indexing_slicing` is
//! denied on [`proto`](super)): a fixed field is read with [`array`] or one
//! of the integer readers, which answer `None` past the end, and a frame is
//! written through a [`Writer`], which fails with
//! [`ErrorKind::BufferTooSmall`] rather than writing past the end.

use crate::error::{Error, ErrorKind, Result};

/// The `N` bytes at `at`, or `None` if `b` ends before.
#[inline]
pub(crate) fn array<const N: usize>(b: &[u8], at: usize) -> Option<[u8; N]> {
    b.get(at..)?.first_chunk::<N>().copied()
}

/// The big-endian `u16` at `at`.
#[inline]
pub(crate) fn be16(b: &[u8], at: usize) -> Option<u16> {
    array(b, at).map(u16::from_be_bytes)
}

/// The little-endian `u16` at `at`.
#[inline]
pub(crate) fn le16(b: &[u8], at: usize) -> Option<u16> {
    array(b, at).map(u16::from_le_bytes)
}

/// The big-endian `u16`s in `b`, two bytes each (an odd last byte left).
#[inline]
pub(crate) fn be16s(b: &[u8]) -> impl Iterator<Item = u16> + '_ {
    b.chunks_exact(2).map(|w| be16(w, 0).unwrap_or(0))
}

/// Bytes `from..to` of `b`, or `None` if that range is not inside `b`.
#[inline]
pub(crate) fn range(b: &[u8], from: usize, to: usize) -> Option<&[u8]> {
    b.get(from..to)
}

/// Writes a frame front to back into a caller's buffer.
pub(crate) struct Writer<'a> {
    buf: &'a mut [u8],
    len: usize,
    context: &'static str,
}

impl<'a> Writer<'a> {
    /// At the front of `buf`; errors name `context`.
    #[inline]
    pub(crate) fn new(buf: &'a mut [u8], context: &'static str) -> Self {
        Self {
            buf,
            len: 0,
            context,
        }
    }

    /// Append `bytes`, or fail with [`ErrorKind::BufferTooSmall`] (writing
    /// nothing).
    #[inline]
    pub(crate) fn put(&mut self, bytes: &[u8]) -> Result<()> {
        // `len` <= the buffer's length, so `len + bytes.len()` cannot
        // overflow
        let dst = self
            .buf
            .get_mut(self.len..self.len + bytes.len())
            .ok_or(Error::new(ErrorKind::BufferTooSmall, self.context))?;
        dst.copy_from_slice(bytes);
        self.len += bytes.len();
        Ok(())
    }

    /// Append one byte.
    #[inline]
    pub(crate) fn byte(&mut self, b: u8) -> Result<()> {
        let dst = self
            .buf
            .get_mut(self.len)
            .ok_or(Error::new(ErrorKind::BufferTooSmall, self.context))?;
        *dst = b;
        self.len += 1;
        Ok(())
    }

    /// The bytes written.
    #[inline]
    pub(crate) fn written(&self) -> &[u8] {
        // `len` never exceeds the buffer (`put` checks): the fallback is
        // never taken
        self.buf.get(..self.len).unwrap_or(&[])
    }
}
