//! The byte tapes that carry a message's numbers from the run's thread to
//! the log's ([`crate::BackgroundSink`]: records' fields, the 3D view's
//! numbers): the primitives both encodings are made of, written and read
//! here once. Little-endian `f64`s, `u32` lengths and counts, words as a
//! length and their UTF-8 bytes. A tape is only ever read by the code that
//! wrote it.

/// Appends `x`.
#[inline]
pub(crate) fn put_f64(out: &mut Vec<u8>, x: f64) {
    out.extend_from_slice(&x.to_le_bytes());
}

/// Appends every value of `xs` (one capacity check for the whole list).
#[inline]
pub(crate) fn put_f64s(out: &mut Vec<u8>, xs: &[f64]) {
    out.reserve(8 * xs.len());
    out.extend(xs.iter().flat_map(|x| x.to_le_bytes()));
}

/// Appends a length or count `n` as a `u32`.
#[inline]
pub(crate) fn put_len(out: &mut Vec<u8>, n: usize) {
    out.extend_from_slice(&(n as u32).to_le_bytes());
}

/// Appends `w`'s length and bytes (a word longer than `u32::MAX` bytes is
/// cut there).
#[inline]
pub(crate) fn put_word(out: &mut Vec<u8>, w: &str) {
    let w = &w.as_bytes()[..w.len().min(u32::MAX as usize)];
    put_len(out, w.len());
    out.extend_from_slice(w);
}

/// Reads a tape front to back; `None` past its end or for bytes that are
/// not what was asked for (a bug of the writer: the reading then stops).
pub(crate) struct Reader<'a> {
    pub(crate) tape: &'a [u8],
    pub(crate) at: usize,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(tape: &'a [u8]) -> Self {
        Self { tape, at: 0 }
    }
    pub(crate) fn bytes(&mut self, n: usize) -> Option<&'a [u8]> {
        let b = self.tape.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(b)
    }
    pub(crate) fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        self.bytes(N)?.try_into().ok()
    }
    pub(crate) fn u8(&mut self) -> Option<u8> {
        self.array::<1>().map(|[b]| b)
    }
    pub(crate) fn len(&mut self) -> Option<usize> {
        self.array().map(u32::from_le_bytes).map(|n| n as usize)
    }
    pub(crate) fn f64(&mut self) -> Option<f64> {
        self.array().map(f64::from_le_bytes)
    }
    /// `K` values [`put_f64s`] wrote.
    pub(crate) fn f64s<const K: usize>(&mut self) -> Option<[f64; K]> {
        let mut out = [0.0; K];
        for o in &mut out {
            *o = self.f64()?;
        }
        Some(out)
    }
    pub(crate) fn str(&mut self, n: usize) -> Option<&'a str> {
        core::str::from_utf8(self.bytes(n)?).ok()
    }
    /// A word [`put_word`] wrote.
    pub(crate) fn word(&mut self) -> Option<&'a str> {
        let n = self.len()?;
        self.str(n)
    }
}
