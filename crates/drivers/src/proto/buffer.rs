//! A fixed-capacity receive buffer for the stream decoders.

/// Bytes received and not yet decoded, at most `N`.
#[derive(Debug, Clone)]
pub struct RxBuffer<const N: usize> {
    data: [u8; N],
    len: usize,
}

impl<const N: usize> Default for RxBuffer<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> RxBuffer<N> {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            data: [0; N],
            len: 0,
        }
    }

    /// Append as much of `bytes` as fits; the number appended.
    pub fn extend(&mut self, bytes: &[u8]) -> usize {
        // `len` <= N always: the free space is `data[len..]`
        let free = self.data.get_mut(self.len..).unwrap_or_default();
        let n = bytes.len().min(free.len());
        if let (Some(dst), Some(src)) = (free.get_mut(..n), bytes.get(..n)) {
            dst.copy_from_slice(src);
        }
        self.len += n;
        n
    }

    /// Append one byte if there is room; whether it was appended. (A
    /// decoder that takes a byte at a time: `extend` with one byte costs a
    /// call to `memcpy`.)
    pub(crate) fn push(&mut self, byte: u8) -> bool {
        match self.data.get_mut(self.len) {
            Some(slot) => {
                *slot = byte;
                self.len += 1;
                true
            }
            None => false,
        }
    }

    /// The bytes held.
    pub fn as_slice(&self) -> &[u8] {
        // `len` <= N always: the fallback is never taken
        self.data.get(..self.len).unwrap_or_default()
    }

    /// Drop the first `n` bytes (all if `n` exceeds the length).
    pub fn consume(&mut self, n: usize) {
        let n = n.min(self.len);
        if let Some(rest) = self.data.get_mut(..self.len) {
            rest.copy_within(n.., 0);
        }
        self.len -= n;
    }

    /// Bytes held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Nothing held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// No room for another byte.
    pub fn is_full(&self) -> bool {
        self.len == N
    }

    /// Drop everything.
    pub fn clear(&mut self) {
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extend_consume_and_capacity() {
        let mut b = RxBuffer::<4>::new();
        assert_eq!(b.extend(&[1, 2, 3]), 3);
        assert_eq!(b.extend(&[4, 5]), 1);
        assert!(b.is_full());
        b.consume(2);
        assert_eq!(b.as_slice(), &[3, 4]);
        b.consume(10);
        assert!(b.is_empty());
    }
}
