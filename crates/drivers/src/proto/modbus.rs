//! Modbus RTU: CRC-16/MODBUS, the register requests a host sends and the
//! replies a device gives, on both sides.
//!
//! A frame is `slave, function, data..., crc_lo, crc_hi`; registers are
//! big-endian. RTU separates frames by silence on the line, which a byte
//! stream does not keep, so both decoders find frames by their shape (the
//! expected slave and function, the length the function implies) and their
//! CRC, and skip a byte at a time past anything else (resynchronisation).
//!
//! Source: Modbus over Serial Line V1.02 and Modbus Application Protocol
//! V1.1b3 (functions 3, 4, 6, 16 and exception replies); CRC-16/MODBUS:
//! polynomial 0xA001 reflected, initial value 0xFFFF, low byte first.

use super::buffer::RxBuffer;
use super::wire::{array, be16, be16s, Writer};
use crate::error::{Error, ErrorKind, Result};

/// Read holding registers.
pub const READ_HOLDING: u8 = 0x03;
/// Read input registers.
pub const READ_INPUT: u8 = 0x04;
/// Write a single register.
pub const WRITE_SINGLE: u8 = 0x06;
/// Write multiple registers.
pub const WRITE_MULTIPLE: u8 = 0x10;
/// Most registers one read may ask for.
pub const MAX_READ: usize = 125;
/// Most registers one write may carry.
pub const MAX_WRITE: usize = 123;
/// Longest RTU frame.
pub const MAX_FRAME: usize = 256;

/// CRC-16/MODBUS of `data`.
pub fn crc16(data: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in data {
        crc ^= b as u16;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xA001
            } else {
                crc >> 1
            };
        }
    }
    crc
}

/// `frame` ends in the CRC of the bytes before it (low byte first).
pub fn crc_ok(frame: &[u8]) -> bool {
    match frame.split_last_chunk::<2>() {
        Some((body, crc)) if !body.is_empty() => crc16(body).to_le_bytes() == *crc,
        _ => false,
    }
}

/// Write `body` and its CRC to `out`.
fn finish(body: &[u8], out: &mut [u8], context: &'static str) -> Result<usize> {
    let n = body.len() + 2;
    let (dst, crc) = out
        .get_mut(..n)
        .and_then(|dst| dst.split_at_mut_checked(body.len()))
        .ok_or(Error::new(ErrorKind::BufferTooSmall, context))?;
    dst.copy_from_slice(body);
    crc.copy_from_slice(&crc16(body).to_le_bytes());
    Ok(n)
}

fn check_count(count: u16, max: usize, context: &'static str) -> Result<()> {
    if count == 0 || count as usize > max {
        return Err(Error::new(ErrorKind::Malformed, context).with_code(count as u32));
    }
    Ok(())
}

/// A request, as a host sends it and a device decodes it.
// Without a heap the registers travel inline: a few hundred bytes on the
// stack, as the frame itself.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Request {
    /// Function 3 (or 4, `input`): `count` registers from `start`.
    Read {
        /// The device's address.
        slave: u8,
        /// Input registers (function 4) rather than holding (3).
        input: bool,
        /// First register.
        start: u16,
        /// Registers, 1 to 125.
        count: u16,
    },
    /// Function 6: one register.
    WriteSingle {
        /// The device's address.
        slave: u8,
        /// The register.
        register: u16,
        /// Its new value.
        value: u16,
    },
    /// Function 16: `count` registers from `start`.
    WriteMultiple {
        /// The device's address.
        slave: u8,
        /// First register.
        start: u16,
        /// Registers, 1 to 123.
        count: u16,
        /// The values; the first `count` are used.
        values: [u16; MAX_WRITE],
    },
}

impl Request {
    /// Read `count` holding registers from `start`.
    pub const fn read_holding(slave: u8, start: u16, count: u16) -> Self {
        Request::Read {
            slave,
            input: false,
            start,
            count,
        }
    }

    /// Write `values` from `start` (function 16).
    pub fn write_multiple(slave: u8, start: u16, values: &[u16]) -> Result<Self> {
        let count = u16::try_from(values.len()).unwrap_or(u16::MAX);
        check_count(count, MAX_WRITE, "modbus: write multiple count")?;
        let mut v = [0u16; MAX_WRITE];
        // `check_count` bounds `values` by MAX_WRITE
        for (d, s) in v.iter_mut().zip(values) {
            *d = *s;
        }
        Ok(Request::WriteMultiple {
            slave,
            start,
            count,
            values: v,
        })
    }

    /// The device addressed.
    pub fn slave(&self) -> u8 {
        match self {
            Request::Read { slave, .. }
            | Request::WriteSingle { slave, .. }
            | Request::WriteMultiple { slave, .. } => *slave,
        }
    }

    /// The function code.
    pub fn function(&self) -> u8 {
        match self {
            Request::Read { input: false, .. } => READ_HOLDING,
            Request::Read { input: true, .. } => READ_INPUT,
            Request::WriteSingle { .. } => WRITE_SINGLE,
            Request::WriteMultiple { .. } => WRITE_MULTIPLE,
        }
    }

    /// The frame, CRC included, in `out`; the number of bytes.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        let mut body = [0u8; MAX_FRAME];
        body[0] = self.slave();
        body[1] = self.function();
        let n = match self {
            Request::Read { start, count, .. } => {
                check_count(*count, MAX_READ, "modbus: read count")?;
                body[2..4].copy_from_slice(&start.to_be_bytes());
                body[4..6].copy_from_slice(&count.to_be_bytes());
                6
            }
            Request::WriteSingle {
                register, value, ..
            } => {
                body[2..4].copy_from_slice(&register.to_be_bytes());
                body[4..6].copy_from_slice(&value.to_be_bytes());
                6
            }
            Request::WriteMultiple {
                start,
                count,
                values,
                ..
            } => {
                check_count(*count, MAX_WRITE, "modbus: write multiple count")?;
                body[2..4].copy_from_slice(&start.to_be_bytes());
                body[4..6].copy_from_slice(&count.to_be_bytes());
                body[6] = (*count * 2) as u8;
                let values = values.iter().take(*count as usize);
                for (dst, v) in body[7..].chunks_exact_mut(2).zip(values) {
                    dst.copy_from_slice(&v.to_be_bytes());
                }
                7 + 2 * *count as usize
            }
        };
        // n <= 7 + 2 * MAX_WRITE < MAX_FRAME: the error is never returned
        let body = body
            .get(..n)
            .ok_or(Error::new(ErrorKind::BufferTooSmall, "modbus: request"))?;
        finish(body, out, "modbus: request")
    }

    /// The length of the request frame that starts `b` (slave, function,
    /// and for function 16 its byte count), if `b` holds enough to tell;
    /// `Err` if `b` cannot start a request this codec knows.
    fn frame_len(b: &[u8]) -> core::result::Result<Option<usize>, ()> {
        match b.get(1) {
            None => Ok(None),
            Some(&(READ_HOLDING | READ_INPUT | WRITE_SINGLE)) => Ok(Some(8)),
            Some(&WRITE_MULTIPLE) => match array::<3>(b, 4) {
                None => Ok(None),
                Some([c0, c1, bytes]) => {
                    let count = u16::from_be_bytes([c0, c1]) as usize;
                    if count == 0 || count > MAX_WRITE || bytes as usize != 2 * count {
                        Err(())
                    } else {
                        Ok(Some(9 + 2 * count))
                    }
                }
            },
            Some(_) => Err(()),
        }
    }

    /// Decode one whole frame (CRC checked).
    pub fn decode(frame: &[u8]) -> Result<Self> {
        const C: &str = "modbus: request";
        match Self::frame_len(frame) {
            Err(()) => return Err(Error::new(ErrorKind::Unsupported, C)),
            Ok(Some(n)) if n == frame.len() => {}
            Ok(_) => return Err(Error::new(ErrorKind::Length, C)),
        }
        if !crc_ok(frame) {
            return Err(Error::new(ErrorKind::Checksum, C));
        }
        // `frame_len` checked the length: the fallbacks are never taken
        let word = |i: usize| be16(frame, i).unwrap_or(0);
        let &[slave, function, ..] = frame else {
            return Err(Error::new(ErrorKind::Length, C));
        };
        Ok(match function {
            READ_HOLDING | READ_INPUT => {
                let count = word(4);
                check_count(count, MAX_READ, "modbus: read count")?;
                Request::Read {
                    slave,
                    input: function == READ_INPUT,
                    start: word(2),
                    count,
                }
            }
            WRITE_SINGLE => Request::WriteSingle {
                slave,
                register: word(2),
                value: word(4),
            },
            _ => {
                let count = word(4);
                let mut values = [0u16; MAX_WRITE];
                let data = be16s(frame.get(7..).unwrap_or(&[]));
                for (v, w) in values.iter_mut().take(count as usize).zip(data) {
                    *v = w;
                }
                Request::WriteMultiple {
                    slave,
                    start: word(2),
                    count,
                    values,
                }
            }
        })
    }
}

/// A device's reply, as a host decodes it.
#[allow(clippy::large_enum_variant)] // inline registers, as for Request
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    /// Registers read (functions 3 and 4).
    Registers {
        /// Registers in the reply.
        count: u16,
        /// Their values; the first `count` are used.
        values: [u16; MAX_READ],
    },
    /// Function 6 echoed.
    WroteSingle {
        /// The register.
        register: u16,
        /// The value written.
        value: u16,
    },
    /// Function 16 acknowledged.
    WroteMultiple {
        /// First register.
        start: u16,
        /// Registers written.
        count: u16,
    },
}

impl Reply {
    /// The values read, if this is a read reply.
    pub fn registers(&self) -> Option<&[u16]> {
        match self {
            Reply::Registers { count, values } => values.get(..*count as usize),
            _ => None,
        }
    }
}

/// Write the reply to a read (function 3 or 4) of `values`.
pub fn encode_read_reply(slave: u8, function: u8, values: &[u16], out: &mut [u8]) -> Result<usize> {
    let count = u16::try_from(values.len()).unwrap_or(u16::MAX);
    check_count(count, MAX_READ, "modbus: read reply count")?;
    let mut body = [0u8; MAX_FRAME];
    let mut w = Writer::new(&mut body, "modbus: read reply");
    w.put(&[slave, function, (2 * values.len()) as u8])?;
    for v in values {
        w.put(&v.to_be_bytes())?;
    }
    finish(w.written(), out, "modbus: read reply")
}

/// Write the reply to a function 6 or 16 request (`a`, `b`: register and
/// value, or start and count).
pub fn encode_write_reply(
    slave: u8,
    function: u8,
    a: u16,
    b: u16,
    out: &mut [u8],
) -> Result<usize> {
    let [a0, a1] = a.to_be_bytes();
    let [b0, b1] = b.to_be_bytes();
    finish(
        &[slave, function, a0, a1, b0, b1],
        out,
        "modbus: write reply",
    )
}

/// Write an exception reply (`code`: 1 illegal function, 2 illegal data
/// address, 3 illegal data value, 4 device failure).
pub fn encode_exception(slave: u8, function: u8, code: u8, out: &mut [u8]) -> Result<usize> {
    finish(&[slave, function | 0x80, code], out, "modbus: exception")
}

/// The reply a host waits for, from the request it sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Pending {
    slave: u8,
    function: u8,
    /// Registers expected (reads), or the echo expected (writes).
    a: u16,
    b: u16,
}

/// A host's reply decoder with an `N`-byte buffer: tell it what was asked
/// ([`ReplyDecoder::expect`]), feed it what the line brings, take the reply.
#[derive(Debug, Clone)]
pub struct ReplyDecoder<const N: usize = MAX_FRAME> {
    rx: RxBuffer<N>,
    pending: Option<Pending>,
    discarded: u64,
}

impl<const N: usize> Default for ReplyDecoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> ReplyDecoder<N> {
    /// Nothing pending.
    pub const fn new() -> Self {
        Self {
            rx: RxBuffer::new(),
            pending: None,
            discarded: 0,
        }
    }

    /// Wait for the reply to `request` (replacing any reply still pending).
    pub fn expect(&mut self, request: &Request) {
        let (a, b) = match request {
            Request::Read { count, .. } => (*count, 0),
            Request::WriteSingle {
                register, value, ..
            } => (*register, *value),
            Request::WriteMultiple { start, count, .. } => (*start, *count),
        };
        self.pending = Some(Pending {
            slave: request.slave(),
            function: request.function(),
            a,
            b,
        });
    }

    /// A reply is awaited.
    pub fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Forget the pending request (after a timeout) and what was received.
    pub fn cancel(&mut self) {
        self.pending = None;
        self.discarded += self.rx.len() as u64;
        self.rx.clear();
    }

    /// Bytes skipped as garbage so far.
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Take as much of `bytes` as the buffer holds; the number taken.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        if self.rx.is_full() {
            // nothing in a full buffer can be a frame any more
            self.discard(1);
        }
        self.rx.extend(bytes)
    }

    fn discard(&mut self, n: usize) {
        let n = n.min(self.rx.len());
        self.discarded += n as u64;
        self.rx.consume(n);
    }

    /// The pending request's reply once it is whole; an error for a reply
    /// that fails its CRC (then skipped) or for an exception reply; `None`
    /// while more bytes are needed.
    pub fn next_reply(&mut self) -> Option<Result<Reply>> {
        const C: &str = "modbus: reply";
        loop {
            let Some(p) = self.pending else {
                let n = self.rx.len();
                self.discard(n);
                return None;
            };
            let buf = self.rx.as_slice();
            let mut start = None;
            for (i, &s) in buf.iter().enumerate() {
                let f = buf.get(i + 1).copied();
                if s == p.slave
                    && (f.is_none() || f == Some(p.function) || f == Some(p.function | 0x80))
                {
                    start = Some(i);
                    break;
                }
            }
            let Some(i) = start else {
                let n = buf.len();
                self.discard(n);
                return None;
            };
            self.discard(i);
            let buf = self.rx.as_slice();
            let &f = buf.get(1)?;
            let len = if f & 0x80 != 0 {
                5
            } else if p.function == READ_HOLDING || p.function == READ_INPUT {
                match buf.get(2) {
                    None => return None,
                    Some(&bc) if bc as usize == 2 * p.a as usize => 5 + bc as usize,
                    Some(_) => {
                        // not the reply: a byte count we did not ask for
                        self.discard(1);
                        continue;
                    }
                }
            } else {
                8
            };
            let frame = buf.get(..len)?;
            if !crc_ok(frame) {
                self.discard(1);
                return Some(Err(Error::new(ErrorKind::Checksum, C)));
            }
            // `frame` holds `len` bytes, `len` from the function: the
            // fallbacks are never taken
            let word = |i: usize| be16(frame, i).unwrap_or(0);
            let reply = if f & 0x80 != 0 {
                Err(Error::new(ErrorKind::Device, "modbus: exception reply")
                    .with_code(frame.get(2).copied().unwrap_or(0) as u32))
            } else if (p.function == READ_HOLDING || p.function == READ_INPUT)
                && p.a as usize > MAX_READ
            {
                // a request `encode` refuses, expected anyway: its reply
                // does not fit a `Reply`
                Err(Error::new(ErrorKind::Malformed, "modbus: read count").with_code(p.a as u32))
            } else if p.function == READ_HOLDING || p.function == READ_INPUT {
                let mut values = [0u16; MAX_READ];
                let data = be16s(frame.get(3..).unwrap_or(&[]));
                for (v, w) in values.iter_mut().take(p.a as usize).zip(data) {
                    *v = w;
                }
                Ok(Reply::Registers { count: p.a, values })
            } else if (word(2), word(4)) != (p.a, p.b) {
                Err(Error::new(
                    ErrorKind::UnexpectedReply,
                    "modbus: write reply echo",
                ))
            } else if p.function == WRITE_SINGLE {
                Ok(Reply::WroteSingle {
                    register: p.a,
                    value: p.b,
                })
            } else {
                Ok(Reply::WroteMultiple {
                    start: p.a,
                    count: p.b,
                })
            };
            self.rx.consume(len);
            self.pending = None;
            return Some(reply);
        }
    }
}

/// A device's request decoder: finds the requests addressed to `slave`
/// in a byte stream, skipping everything else.
#[derive(Debug, Clone)]
pub struct RequestDecoder<const N: usize = MAX_FRAME> {
    slave: u8,
    rx: RxBuffer<N>,
    discarded: u64,
}

impl<const N: usize> RequestDecoder<N> {
    /// For the device at address `slave`.
    pub const fn new(slave: u8) -> Self {
        Self {
            slave,
            rx: RxBuffer::new(),
            discarded: 0,
        }
    }

    /// Bytes skipped so far.
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Take as much of `bytes` as the buffer holds; the number taken.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        if self.rx.is_full() {
            self.discarded += 1;
            self.rx.consume(1);
        }
        self.rx.extend(bytes)
    }

    /// The next whole request; an error for a request-shaped frame whose
    /// CRC fails (then skipped); `None` while more bytes are needed.
    pub fn next_request(&mut self) -> Option<Result<Request>> {
        loop {
            let buf = self.rx.as_slice();
            let &s = buf.first()?;
            if s != self.slave {
                self.discarded += 1;
                self.rx.consume(1);
                continue;
            }
            let len = match Request::frame_len(buf) {
                Ok(None) => return None,
                Err(()) => {
                    self.discarded += 1;
                    self.rx.consume(1);
                    continue;
                }
                Ok(Some(n)) => n,
            };
            let r = Request::decode(buf.get(..len)?);
            if r.is_err() {
                self.discarded += 1;
                self.rx.consume(1);
            } else {
                self.rx.consume(len);
            }
            return Some(r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_the_documented_ft300_request() {
        // PROTOCOLS.md / Robotiq FT 300 manual: read 180..185 from slave 9
        let mut b = [0u8; 8];
        let n = Request::read_holding(9, 180, 6).encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x09, 0x03, 0x00, 0xB4, 0x00, 0x06, 0x84, 0xA6]);
        // the standard check value of CRC-16/MODBUS
        assert_eq!(crc16(b"123456789"), 0x4B37);
    }

    #[test]
    fn write_multiple_of_the_documented_stream_start() {
        let mut b = [0u8; 16];
        let r = Request::write_multiple(9, 410, &[0x0200]).unwrap();
        let n = r.encode(&mut b).unwrap();
        assert_eq!(
            &b[..n],
            &[0x09, 0x10, 0x01, 0x9A, 0x00, 0x01, 0x02, 0x02, 0x00, 0xCD, 0xCA]
        );
        assert_eq!(Request::decode(&b[..n]).unwrap(), r);
    }

    #[test]
    fn request_decoder_skips_garbage_and_bad_crc() {
        let mut d = RequestDecoder::<64>::new(9);
        let mut good = [0u8; 8];
        Request::read_holding(9, 180, 6).encode(&mut good).unwrap();
        let mut bad = good;
        bad[7] ^= 1;
        d.feed(&[0xFF, 0xFF, 0x01, 0x09]);
        assert!(d.next_request().is_none());
        d.feed(&bad[1..]);
        // the stray 0x09 and the bad frame: one CRC error, then resync
        let mut errors = 0;
        while let Some(r) = d.next_request() {
            assert_eq!(r.unwrap_err().kind(), ErrorKind::Checksum);
            errors += 1;
        }
        assert!(errors >= 1);
        d.feed(&good[..5]);
        assert!(d.next_request().is_none(), "truncated: wait");
        d.feed(&good[5..]);
        let r = loop {
            match d.next_request() {
                Some(Ok(r)) => break r,
                Some(Err(_)) => continue,
                None => panic!("the good frame was lost"),
            }
        };
        assert_eq!(r, Request::read_holding(9, 180, 6));
    }

    #[test]
    fn reply_decoder_reads_registers_after_garbage() {
        let mut d = ReplyDecoder::<256>::new();
        let req = Request::read_holding(9, 180, 6);
        d.expect(&req);
        let mut reply = [0u8; 32];
        let vals = [100u16, 0xFF9C, 0, 1000, 0, 0xFC18];
        let n = encode_read_reply(9, 3, &vals, &mut reply).unwrap();
        d.feed(&[0x00, 0x09, 0x55, 0x20, 0x4E]);
        d.feed(&reply[..n - 1]);
        assert!(d.next_reply().is_none());
        d.feed(&reply[n - 1..n]);
        let r = d.next_reply().unwrap().unwrap();
        assert_eq!(r.registers().unwrap(), &vals);
        assert_eq!(d.discarded(), 5);
        assert!(!d.is_pending());
    }

    #[test]
    fn reply_decoder_reports_bad_crc_exception_and_wrong_echo() {
        let mut d = ReplyDecoder::<256>::new();
        let req = Request::read_holding(9, 180, 6);
        d.expect(&req);
        let mut reply = [0u8; 32];
        let n = encode_read_reply(9, 3, &[1, 2, 3, 4, 5, 6], &mut reply).unwrap();
        reply[4] ^= 0x10;
        d.feed(&reply[..n]);
        assert_eq!(
            d.next_reply().unwrap().unwrap_err().kind(),
            ErrorKind::Checksum
        );
        assert!(d.next_reply().is_none());
        assert!(d.is_pending());

        let n = encode_exception(9, 3, 2, &mut reply).unwrap();
        d.feed(&reply[..n]);
        let e = d.next_reply().unwrap().unwrap_err();
        assert_eq!((e.kind(), e.code()), (ErrorKind::Device, Some(2)));

        let w = Request::write_multiple(9, 410, &[0x0200]).unwrap();
        d.expect(&w);
        let n = encode_write_reply(9, WRITE_MULTIPLE, 411, 1, &mut reply).unwrap();
        d.feed(&reply[..n]);
        assert_eq!(
            d.next_reply().unwrap().unwrap_err().kind(),
            ErrorKind::UnexpectedReply
        );
        d.expect(&w);
        let n = encode_write_reply(9, WRITE_MULTIPLE, 410, 1, &mut reply).unwrap();
        d.feed(&reply[..n]);
        assert_eq!(
            d.next_reply().unwrap().unwrap(),
            Reply::WroteMultiple {
                start: 410,
                count: 1
            }
        );
    }

    #[test]
    fn counts_out_of_range_are_refused() {
        let mut b = [0u8; 300];
        assert!(Request::read_holding(9, 0, 0).encode(&mut b).is_err());
        assert!(Request::read_holding(9, 0, 126).encode(&mut b).is_err());
        assert!(Request::write_multiple(9, 0, &[0; 124]).is_err());
        assert_eq!(
            Request::read_holding(9, 0, 1)
                .encode(&mut b[..7])
                .unwrap_err()
                .kind(),
            ErrorKind::BufferTooSmall
        );
    }
}
