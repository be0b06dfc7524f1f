//! slcan: the Lawicel ASCII protocol for CAN over a serial line.
//!
//! Every message is a line ended by CR (`\r`). Frames: `tIIIL<data>`
//! (11-bit id), `TIIIIIIIIL<data>` (29-bit id), `rIIIL` and `RIIIIIIIIL`
//! (remote), hex digits, an optional 4-digit millisecond timestamp after
//! the data. Commands: `Sn` bit rate, `O` open, `L` open listen-only, `C`
//! close, `V` version, `N` serial number, `F` status flags, `Zn`
//! timestamps. An adapter answers a command with CR (ok) or BEL (error)
//! and may acknowledge a sent frame with `z` / `Z`.
//!
//! Peers differ in what they send (python-can's slcan sends `C`, `S6`, an
//! empty line and `O`, and ignores the answers), so the decoder tolerates
//! empty lines and LF, does not need acks, and skips an unreadable line up
//! to its CR with one error.
//!
//! Source: Lawicel CANUSB manual (command table); python-can
//! can/interfaces/slcan.py.

use super::buffer::RxBuffer;
use super::wire::Writer;
use crate::error::{Error, ErrorKind, Result};

/// Longest line: `T` + 8 + 1 + 16 + 4 timestamp digits.
pub const MAX_LINE: usize = 30;
/// CR, the line end.
pub const CR: u8 = b'\r';
/// BEL, an adapter's error answer.
pub const BEL: u8 = 0x07;

/// A CAN identifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Id {
    /// 11-bit.
    Standard(u16),
    /// 29-bit.
    Extended(u32),
}

impl Id {
    /// The numeric identifier.
    pub fn raw(&self) -> u32 {
        match self {
            Id::Standard(id) => *id as u32,
            Id::Extended(id) => *id,
        }
    }
}

/// A classic CAN frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// Identifier.
    pub id: Id,
    /// A remote (request) frame: no data, `dlc` says how much is asked for.
    pub remote: bool,
    /// Data length code, 0 to 8.
    pub dlc: u8,
    /// Data; the first `dlc` bytes are used.
    pub data: [u8; 8],
    /// Adapter timestamp, ms (0..60000), when present.
    pub timestamp_ms: Option<u16>,
}

impl Frame {
    /// A data frame with an 11-bit id; `None` if the id or the length is
    /// out of range.
    pub fn new(id: u16, data: &[u8]) -> Option<Self> {
        if id > 0x7FF || data.len() > 8 {
            return None;
        }
        let mut d = [0u8; 8];
        for (b, v) in d.iter_mut().zip(data) {
            *b = *v;
        }
        Some(Self {
            id: Id::Standard(id),
            remote: false,
            dlc: data.len() as u8,
            data: d,
            timestamp_ms: None,
        })
    }

    /// The data bytes.
    pub fn data(&self) -> &[u8] {
        self.data.get(..self.dlc as usize).unwrap_or(&self.data)
    }

    /// The 11-bit id, if it is one.
    pub fn standard_id(&self) -> Option<u16> {
        match self.id {
            Id::Standard(id) => Some(id),
            Id::Extended(_) => None,
        }
    }

    /// The slcan line, CR included.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        const C: &str = "slcan: frame";
        let (letter, digits, id) = match (self.id, self.remote) {
            (Id::Standard(id), false) if id <= 0x7FF => (b't', 3, id as u32),
            (Id::Standard(id), true) if id <= 0x7FF => (b'r', 3, id as u32),
            (Id::Extended(id), false) if id <= 0x1FFF_FFFF => (b'T', 8, id),
            (Id::Extended(id), true) if id <= 0x1FFF_FFFF => (b'R', 8, id),
            _ => {
                return Err(Error::new(
                    ErrorKind::Malformed,
                    "slcan: frame id out of range",
                ))
            }
        };
        if self.dlc > 8 {
            return Err(Error::new(
                ErrorKind::Malformed,
                "slcan: frame length over 8",
            ));
        }
        // the longest line is MAX_LINE + 1 bytes: the writer's error is
        // never returned
        let mut b = [0u8; MAX_LINE + 1];
        let mut w = Writer::new(&mut b, C);
        w.byte(letter)?;
        for k in (0..digits).rev() {
            w.byte(hex_digit(id >> (4 * k)))?;
        }
        w.byte(b'0' + self.dlc)?;
        if !self.remote {
            for &byte in self.data() {
                w.put(&[hex_digit(u32::from(byte >> 4)), hex_digit(u32::from(byte))])?;
            }
        }
        if let Some(t) = self.timestamp_ms {
            for k in (0..4).rev() {
                w.byte(hex_digit(u32::from(t >> (4 * k))))?;
            }
        }
        w.byte(CR)?;
        super::put(out, w.written(), C)
    }
}

const HEX: [u8; 16] = *b"0123456789ABCDEF";

/// The upper-case hex digit of `v`'s low four bits.
#[inline]
fn hex_digit(v: u32) -> u8 {
    // the index is under 16: the fallback is never taken
    HEX.get((v & 0xF) as usize).copied().unwrap_or(b'0')
}

fn hex(c: u8) -> Option<u32> {
    match c {
        b'0'..=b'9' => Some((c - b'0') as u32),
        b'a'..=b'f' => Some((c - b'a' + 10) as u32),
        b'A'..=b'F' => Some((c - b'A' + 10) as u32),
        _ => None,
    }
}

fn hex_field(s: &[u8]) -> Option<u32> {
    s.iter().try_fold(0u32, |acc, &c| Some(acc << 4 | hex(c)?))
}

/// CAN bit rates of the `Sn` command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bitrate {
    /// S0: 10 kbit/s.
    K10,
    /// S1: 20 kbit/s.
    K20,
    /// S2: 50 kbit/s.
    K50,
    /// S3: 100 kbit/s.
    K100,
    /// S4: 125 kbit/s.
    K125,
    /// S5: 250 kbit/s.
    K250,
    /// S6: 500 kbit/s.
    K500,
    /// S7: 800 kbit/s.
    K800,
    /// S8: 1 Mbit/s.
    M1,
}

impl Bitrate {
    const ALL: [Bitrate; 9] = [
        Bitrate::K10,
        Bitrate::K20,
        Bitrate::K50,
        Bitrate::K100,
        Bitrate::K125,
        Bitrate::K250,
        Bitrate::K500,
        Bitrate::K800,
        Bitrate::M1,
    ];

    /// Bits per second.
    pub fn bits_per_second(self) -> u32 {
        match self {
            Bitrate::K10 => 10_000,
            Bitrate::K20 => 20_000,
            Bitrate::K50 => 50_000,
            Bitrate::K100 => 100_000,
            Bitrate::K125 => 125_000,
            Bitrate::K250 => 250_000,
            Bitrate::K500 => 500_000,
            Bitrate::K800 => 800_000,
            Bitrate::M1 => 1_000_000,
        }
    }

    /// The bit rate of `bps` bits per second, if slcan has it.
    pub fn from_bits_per_second(bps: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.bits_per_second() == bps)
    }
}

/// A command from a host to an adapter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// `Sn`: set the bit rate.
    Bitrate(Bitrate),
    /// `O`: open the channel.
    Open,
    /// `L`: open listen-only.
    ListenOnly,
    /// `C`: close the channel.
    Close,
    /// `V`: ask the version.
    Version,
    /// `N`: ask the serial number.
    SerialNumber,
    /// `F`: ask the status flags.
    Status,
    /// `Zn`: timestamps on (`true`) or off.
    Timestamps(bool),
}

impl Command {
    /// The command line, CR included.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        let line: &[u8] = match self {
            Command::Bitrate(r) => &[b'S', b'0' + *r as u8, CR],
            Command::Open => &[b'O', CR],
            Command::ListenOnly => &[b'L', CR],
            Command::Close => &[b'C', CR],
            Command::Version => &[b'V', CR],
            Command::SerialNumber => &[b'N', CR],
            Command::Status => &[b'F', CR],
            Command::Timestamps(false) => &[b'Z', b'0', CR],
            Command::Timestamps(true) => &[b'Z', b'1', CR],
        };
        super::put(out, line, "slcan: command")
    }
}

/// One decoded line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line {
    /// A CAN frame.
    Frame(Frame),
    /// A host's command (what an adapter receives).
    Command(Command),
    /// An empty line: an adapter's "ok", or a host's flush.
    Ok,
    /// BEL: the adapter refused the last command.
    Refused,
    /// `z` / `Z`: a sent frame acknowledged.
    Sent,
    /// An answer to `V` (hardware, software version), `N` (serial, as four
    /// ASCII bytes) or `F` (status flags).
    Info {
        /// `b'V'`, `b'N'` or `b'F'`.
        kind: u8,
        /// The answer's characters after the letter (up to 4).
        text: [u8; 4],
    },
}

/// Finds lines in a byte stream from either side of an slcan link.
#[derive(Debug, Clone, Default)]
pub struct Decoder {
    rx: RxBuffer<{ MAX_LINE + 2 }>,
    overlong: bool,
    discarded: u64,
}

impl Decoder {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            rx: RxBuffer::new(),
            overlong: false,
            discarded: 0,
        }
    }

    /// Bytes skipped in lines that could not be read.
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Take as much of `bytes` as the buffer holds; the number taken. A
    /// line longer than any slcan line is dropped up to its CR.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        let mut taken = 0;
        for &c in bytes {
            if self.overlong {
                taken += 1;
                self.discarded += 1;
                if c == CR || c == BEL {
                    self.overlong = false;
                }
                continue;
            }
            if self.rx.is_full() {
                if self.rx.as_slice().iter().any(|&b| b == CR || b == BEL) {
                    // whole lines waiting: let the caller take them first
                    break;
                }
                self.discarded += self.rx.len() as u64 + 1;
                self.rx.clear();
                taken += 1;
                self.overlong = !(c == CR || c == BEL);
                continue;
            }
            self.rx.push(c);
            taken += 1;
        }
        taken
    }

    /// The next whole line; an error for a line that is not slcan (skipped
    /// whole); `None` while more bytes are needed.
    pub fn next_line(&mut self) -> Option<Result<Line>> {
        loop {
            let buf = self.rx.as_slice();
            let end = buf
                .iter()
                .position(|&b| b == CR || b == BEL || b == b'\n')?;
            // `end` is a position in `buf`: `?` never returns here
            let (line, tail) = buf.split_at_checked(end)?;
            let &term = tail.first()?;
            let r = if term == BEL {
                if line.is_empty() {
                    Ok(Line::Refused)
                } else {
                    Err(Error::new(ErrorKind::Malformed, "slcan: text before BEL"))
                }
            } else if line.is_empty() {
                if term == b'\n' {
                    self.rx.consume(end + 1);
                    continue; // LF after CR, or a bare LF
                }
                Ok(Line::Ok)
            } else {
                parse(line)
            };
            if r.is_err() {
                self.discarded += end as u64;
            }
            self.rx.consume(end + 1);
            return Some(r);
        }
    }
}

fn parse(line: &[u8]) -> Result<Line> {
    let bad = |what: &'static str| Err(Error::new(ErrorKind::Malformed, what));
    let Some((&first, rest)) = line.split_first() else {
        return bad("slcan: empty line");
    };
    match first {
        b't' | b'T' | b'r' | b'R' => {
            let ext = first.is_ascii_uppercase();
            let remote = first == b'r' || first == b'R';
            let digits = if ext { 8 } else { 3 };
            let Some(idf) = rest.get(..digits) else {
                return bad("slcan: frame id truncated");
            };
            let Some(id) = hex_field(idf) else {
                return bad("slcan: frame id not hex");
            };
            let Some(&l) = rest.get(digits) else {
                return bad("slcan: frame length missing");
            };
            let dlc = match l {
                b'0'..=b'8' => l - b'0',
                _ => return bad("slcan: frame length not 0..8"),
            };
            let body = rest.get(digits + 1..).unwrap_or(&[]);
            let data_chars = if remote { 0 } else { 2 * dlc as usize };
            let length = Error::new(ErrorKind::Length, "slcan: frame data length");
            let (data_hex, timestamp) = body.split_at_checked(data_chars).ok_or(length)?;
            let timestamp_ms = match timestamp.len() {
                0 => None,
                4 => match hex_field(timestamp) {
                    Some(t) => Some(t as u16),
                    None => return bad("slcan: timestamp not hex"),
                },
                _ => return Err(length),
            };
            let mut data = [0u8; 8];
            for (d, pair) in data.iter_mut().zip(data_hex.chunks_exact(2)) {
                match hex_field(pair) {
                    Some(v) => *d = v as u8,
                    None => return bad("slcan: frame data not hex"),
                }
            }
            let id = if ext {
                if id > 0x1FFF_FFFF {
                    return bad("slcan: extended id over 29 bits");
                }
                Id::Extended(id)
            } else {
                if id > 0x7FF {
                    return bad("slcan: standard id over 11 bits");
                }
                Id::Standard(id as u16)
            };
            Ok(Line::Frame(Frame {
                id,
                remote,
                dlc,
                data,
                timestamp_ms,
            }))
        }
        b'S' => match rest {
            [d] => match Bitrate::ALL.get(usize::from(d.wrapping_sub(b'0'))) {
                Some(&r) => Ok(Line::Command(Command::Bitrate(r))),
                None => bad("slcan: bit rate not S0..S8"),
            },
            _ => bad("slcan: bit rate not S0..S8"),
        },
        b'O' | b'L' | b'C' if rest.is_empty() => Ok(Line::Command(match first {
            b'O' => Command::Open,
            b'L' => Command::ListenOnly,
            _ => Command::Close,
        })),
        b'z' | b'Z' if rest.is_empty() => Ok(Line::Sent),
        b'Z' => match rest {
            [b'0'] => Ok(Line::Command(Command::Timestamps(false))),
            [b'1'] => Ok(Line::Command(Command::Timestamps(true))),
            _ => bad("slcan: Z not Z0 or Z1"),
        },
        b'V' | b'N' | b'F' if rest.is_empty() => Ok(Line::Command(match first {
            b'V' => Command::Version,
            b'N' => Command::SerialNumber,
            _ => Command::Status,
        })),
        k @ (b'V' | b'N' | b'F') if rest.len() <= 4 => {
            let mut text = [0u8; 4];
            for (t, c) in text.iter_mut().zip(rest) {
                *t = *c;
            }
            Ok(Line::Info { kind: k, text })
        }
        _ => bad("slcan: unknown line"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// Feed `input` whole, taking lines as they come.
    fn lines(d: &mut Decoder, mut input: &[u8]) -> Vec<Result<Line>> {
        let mut out = Vec::new();
        loop {
            let n = d.feed(input);
            input = &input[n..];
            while let Some(l) = d.next_line() {
                out.push(l);
            }
            if input.is_empty() {
                return out;
            }
        }
    }

    fn encode(f: &Frame) -> ([u8; 32], usize) {
        let mut b = [0u8; 32];
        let n = f.encode(&mut b).unwrap();
        (b, n)
    }

    #[test]
    fn frames_as_in_the_lawicel_manual() {
        // manual: t10021133 sends id 0x100, 2 bytes 0x11 0x33
        let f = Frame::new(0x100, &[0x11, 0x33]).unwrap();
        let (b, n) = encode(&f);
        assert_eq!(&b[..n], b"t10021133\r");
        let ext = Frame {
            id: Id::Extended(0x0000_0100),
            remote: false,
            dlc: 2,
            data: [0xAA, 0x55, 0, 0, 0, 0, 0, 0],
            timestamp_ms: None,
        };
        let (b, n) = encode(&ext);
        assert_eq!(&b[..n], b"T000001002AA55\r");
        let rtr = Frame {
            remote: true,
            ..Frame::new(0x7FF, &[0; 4]).unwrap()
        };
        let (b, n) = encode(&rtr);
        assert_eq!(&b[..n], b"r7FF4\r");
    }

    #[test]
    fn decode_frames_commands_and_answers() {
        let mut d = Decoder::new();
        let got: Vec<_> = lines(
            &mut d,
            b"C\rS6\r\rO\rt10021133\rt7FF81122334455667788EA5F\rr1230\rz\r\x07V1013\r",
        )
        .into_iter()
        .map(|l| Some(l.unwrap()))
        .collect();
        assert_eq!(got.len(), 10);
        assert_eq!(got[0], Some(Line::Command(Command::Close)));
        assert_eq!(got[1], Some(Line::Command(Command::Bitrate(Bitrate::K500))));
        assert_eq!(got[2], Some(Line::Ok));
        assert_eq!(got[3], Some(Line::Command(Command::Open)));
        let Some(Line::Frame(f)) = got[4] else {
            panic!()
        };
        assert_eq!(
            (f.standard_id(), f.data()),
            (Some(0x100), &[0x11, 0x33][..])
        );
        let Some(Line::Frame(f)) = got[5] else {
            panic!()
        };
        assert_eq!(f.data(), &[0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88]);
        assert_eq!(f.timestamp_ms, Some(0xEA5F));
        let Some(Line::Frame(f)) = got[6] else {
            panic!()
        };
        assert!(f.remote && f.dlc == 0);
        assert_eq!(got[7], Some(Line::Sent));
        assert_eq!(got[8], Some(Line::Refused));
        assert!(matches!(got[9], Some(Line::Info { kind: b'V', text }) if &text == b"1013"));
    }

    #[test]
    fn garbage_truncation_and_bad_fields_skip_one_line() {
        let mut d = Decoder::new();
        let kinds: Vec<_> = lines(&mut d, b"t1002113\rt10X0\rt8000\rxyz\rt1\r\nt1000\r")
            .into_iter()
            .map(|l| l.map_err(|e| e.kind()))
            .collect();
        assert_eq!(kinds.len(), 6);
        assert_eq!(kinds[0], Err(ErrorKind::Length)); // 3 data digits for 2 bytes
        assert_eq!(kinds[1], Err(ErrorKind::Malformed));
        assert_eq!(kinds[2], Err(ErrorKind::Malformed)); // id 0x800 > 11 bits
        assert_eq!(kinds[3], Err(ErrorKind::Malformed));
        assert_eq!(kinds[4], Err(ErrorKind::Malformed));
        assert!(matches!(kinds[5], Ok(Line::Frame(f)) if f.dlc == 0));
    }

    #[test]
    fn overlong_line_is_dropped_to_its_cr() {
        let mut d = Decoder::new();
        let junk = [b'A'; 100];
        assert_eq!(d.feed(&junk), 100);
        let got = lines(&mut d, b"\rt1001FF\r");
        assert_eq!(got.len(), 1);
        assert!(matches!(got[0], Ok(Line::Frame(f)) if f.data() == [0xFF]));
        assert!(d.discarded() >= 100);
    }

    #[test]
    fn truncated_line_waits_and_commands_encode() {
        let mut d = Decoder::new();
        d.feed(b"t10021");
        assert!(d.next_line().is_none());
        d.feed(b"133\r");
        assert!(matches!(d.next_line(), Some(Ok(Line::Frame(_)))));
        let mut b = [0u8; 4];
        let n = Command::Bitrate(Bitrate::M1).encode(&mut b).unwrap();
        assert_eq!(&b[..n], b"S8\r");
        assert_eq!(Bitrate::from_bits_per_second(500_000), Some(Bitrate::K500));
        assert!(Frame::new(0x800, &[]).is_none());
    }
}
