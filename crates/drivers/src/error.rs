//! The one error type of the drivers: a kind (what went wrong, in a few
//! words a program can match on) and the place in the protocol it went
//! wrong (a static description, so the type stays `Copy` and needs no heap).

use core::fmt;

/// What went wrong, in the manner of `embedded_can::ErrorKind`: coarse,
/// matchable, and open to more variants.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The caller's buffer cannot hold the encoded frame, or a decoder's
    /// buffer is full.
    BufferTooSmall,
    /// A checksum (CRC) did not match the frame's content.
    Checksum,
    /// A length or size field disagrees with the bytes received, or a frame
    /// ended early.
    Length,
    /// A field holds a value the protocol does not allow.
    Malformed,
    /// A valid frame the codec does not implement (for example a segmented
    /// SDO transfer).
    Unsupported,
    /// The frame answers a request other than the one pending.
    UnexpectedReply,
    /// The device reported an error (a Modbus exception, an SDO abort, a
    /// non-zero Net F/T status, a CiA 402 fault, an RTDE refusal).
    Device,
    /// No answer, or no data, within the timeout.
    Timeout,
    /// The peer closed the connection.
    Closed,
    /// The operating system refused an I/O operation (std transports).
    Io,
    /// A configuration value (address, port, recipe) is not usable.
    Config,
}

impl ErrorKind {
    /// A short description.
    pub fn as_str(&self) -> &'static str {
        match self {
            ErrorKind::BufferTooSmall => "buffer too small",
            ErrorKind::Checksum => "checksum mismatch",
            ErrorKind::Length => "bad length",
            ErrorKind::Malformed => "malformed frame",
            ErrorKind::Unsupported => "unsupported frame",
            ErrorKind::UnexpectedReply => "unexpected reply",
            ErrorKind::Device => "device error",
            ErrorKind::Timeout => "timeout",
            ErrorKind::Closed => "connection closed",
            ErrorKind::Io => "I/O error",
            ErrorKind::Config => "configuration error",
        }
    }
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A driver error: its [`ErrorKind`], where it arose, and a code the device
/// gave when it gave one (a Modbus exception code, an SDO abort code, a
/// Net F/T status word).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Error {
    kind: ErrorKind,
    context: &'static str,
    code: Option<u32>,
}

impl Error {
    /// An error of `kind` arising in `context` (for example
    /// `"modbus: read holding registers reply"`).
    pub const fn new(kind: ErrorKind, context: &'static str) -> Self {
        Self {
            kind,
            context,
            code: None,
        }
    }

    /// With the device's own error code.
    pub const fn with_code(mut self, code: u32) -> Self {
        self.code = Some(code);
        self
    }

    /// What went wrong.
    pub const fn kind(&self) -> ErrorKind {
        self.kind
    }

    /// Where it went wrong.
    pub const fn context(&self) -> &'static str {
        self.context
    }

    /// The device's error code, if it gave one.
    pub const fn code(&self) -> Option<u32> {
        self.code
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.context, self.kind)?;
        if let Some(code) = self.code {
            write!(f, " (code 0x{code:X})")?;
        }
        Ok(())
    }
}

impl core::error::Error for Error {}

/// `Result` with the drivers' [`Error`].
pub type Result<T> = core::result::Result<T, Error>;
