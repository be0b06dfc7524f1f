//! Robotiq FT 300: its Modbus registers and its stream mode.
//!
//! Over Modbus RTU (19200 8N1, slave 9, [`super::modbus`]), registers 180 to
//! 185 hold `Fx Fy Fz` in N x 100 and `Mx My Mz` in N·m x 1000, signed.
//! Writing 0x0200 to register 410 starts the stream: 16-byte frames at about
//! 100 Hz, `0x20 0x4E`, six little-endian i16 in the registers' scaling,
//! and the CRC-16/MODBUS of the first 14 bytes, low byte first. About 50
//! bytes of 0xFF (a "jam signal") stop it, and the sensor is back on Modbus.
//! A sensor may be streaming already when a host opens the port (it keeps
//! streaming across host restarts), so a host first stops the stream.
//!
//! Sources: Robotiq FT 300 instruction manual (register map, stream mode);
//! Robotiq's driver rq_sensor_com.c (frame search by header and CRC over
//! 14 bytes, jam signal of 50 x 0xFF, stopping the stream after boot).

use super::buffer::RxBuffer;
use super::modbus::{self, Request};
use super::wire::le16;
use crate::error::{Error, ErrorKind, Result};

/// The sensor's Modbus address.
pub const SLAVE: u8 = 9;
/// The serial line's baud rate (8 data bits, no parity, 1 stop bit).
pub const BAUD: u32 = 19200;
/// First of the six force/torque registers.
pub const REG_FORCE: u16 = 180;
/// First of the three acceleration registers (1/1000 g).
pub const REG_ACCEL: u16 = 190;
/// The output selection register: 0x0200 starts the stream.
pub const REG_STREAM: u16 = 410;
/// The value of [`REG_STREAM`] that starts the stream.
pub const STREAM_START: u16 = 0x0200;
/// Firmware version, ASCII, two characters a register.
pub const REG_FIRMWARE: u16 = 500;
/// Serial number (four registers).
pub const REG_SERIAL: u16 = 510;
/// Production year.
pub const REG_YEAR: u16 = 514;
/// A stream frame's two first bytes.
pub const STREAM_HEADER: [u8; 2] = [0x20, 0x4E];
/// Bytes in a stream frame.
pub const STREAM_FRAME_LEN: usize = 16;
/// The jam signal's byte.
pub const JAM_BYTE: u8 = 0xFF;
/// The jam signal's length.
pub const JAM_LEN: usize = 50;

/// One force/torque sample in the sensor's integer scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sample {
    /// `[Fx, Fy, Fz]` in N x 100 and `[Mx, My, Mz]` in N·m x 1000.
    pub raw: [i16; 6],
}

impl Sample {
    /// `[Fx, Fy, Fz, Mx, My, Mz]` in N and N·m.
    pub fn to_si(&self) -> [f64; 6] {
        let mut out = [0.0; 6];
        for (i, (o, r)) in out.iter_mut().zip(self.raw).enumerate() {
            *o = r as f64 / if i < 3 { 100.0 } else { 1000.0 };
        }
        out
    }

    /// The sample nearest to `si` (N and N·m), saturated at the i16 range.
    pub fn from_si(si: &[f64; 6]) -> Self {
        let mut raw = [0i16; 6];
        for (i, (r, v)) in raw.iter_mut().zip(si).enumerate() {
            let c = v * if i < 3 { 100.0 } else { 1000.0 };
            *r = if c >= 0.0 { c + 0.5 } else { c - 0.5 } as i16;
        }
        Self { raw }
    }

    /// From the six registers 180..185 (two's complement).
    pub fn from_registers(regs: &[u16]) -> Result<Self> {
        let regs: &[u16; 6] = regs
            .try_into()
            .map_err(|_| Error::new(ErrorKind::Length, "ft300: force registers"))?;
        let mut raw = [0i16; 6];
        for (r, v) in raw.iter_mut().zip(regs) {
            *r = *v as i16;
        }
        Ok(Self { raw })
    }

    /// The six registers 180..185.
    pub fn to_registers(&self) -> [u16; 6] {
        self.raw.map(|r| r as u16)
    }

    /// The stream frame carrying this sample (the sensor's side).
    pub fn encode_stream_frame(&self, out: &mut [u8]) -> Result<usize> {
        // fixed offsets (a loop over two-byte chunks costs a third more)
        let [h0, h1] = STREAM_HEADER;
        let r = self.raw.map(i16::to_le_bytes);
        #[rustfmt::skip]
        let mut b = [
            h0, h1,
            r[0][0], r[0][1], r[1][0], r[1][1], r[2][0], r[2][1],
            r[3][0], r[3][1], r[4][0], r[4][1], r[5][0], r[5][1],
            0, 0,
        ];
        let crc = modbus::crc16(&b[..14]);
        b[14..].copy_from_slice(&crc.to_le_bytes());
        super::put(out, &b, "ft300: stream frame")
    }
}

/// The request that reads the force/torque registers:
/// `09 03 00 B4 00 06 84 A6`.
pub const fn read_force_request() -> Request {
    Request::read_holding(SLAVE, REG_FORCE, 6)
}

/// The request that starts the stream:
/// `09 10 01 9A 00 01 02 02 00 CD CA`.
pub fn start_stream_request() -> Request {
    let mut values = [0u16; modbus::MAX_WRITE];
    values[0] = STREAM_START;
    Request::WriteMultiple {
        slave: SLAVE,
        start: REG_STREAM,
        count: 1,
        values,
    }
}

/// The jam signal that stops a stream, into `out`.
pub fn encode_stop_stream(out: &mut [u8]) -> Result<usize> {
    let dst = out
        .get_mut(..JAM_LEN)
        .ok_or(Error::new(ErrorKind::BufferTooSmall, "ft300: stop stream"))?;
    dst.fill(JAM_BYTE);
    Ok(JAM_LEN)
}

/// Finds stream frames in what the sensor sends: by header and CRC,
/// skipping a byte at a time past anything else.
#[derive(Debug, Clone)]
pub struct StreamDecoder<const N: usize = 64> {
    rx: RxBuffer<N>,
    discarded: u64,
    frames: u64,
    bad_crc: u64,
}

impl<const N: usize> Default for StreamDecoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> StreamDecoder<N> {
    /// Empty.
    pub const fn new() -> Self {
        Self {
            rx: RxBuffer::new(),
            discarded: 0,
            frames: 0,
            bad_crc: 0,
        }
    }

    /// Take as much of `bytes` as the buffer holds; the number taken.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        self.rx.extend(bytes)
    }

    /// Bytes skipped (outside any frame, or in a frame that failed its CRC).
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Good frames decoded.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Frames whose CRC failed.
    pub fn bad_crc(&self) -> u64 {
        self.bad_crc
    }

    /// The next good sample; an error for a header whose frame fails its CRC
    /// (one byte is then skipped, so a real frame inside it is still found);
    /// `None` while more bytes are needed.
    pub fn next_sample(&mut self) -> Option<Result<Sample>> {
        loop {
            let buf = self.rx.as_slice();
            let at = buf.windows(2).position(|w| w == STREAM_HEADER).unwrap_or(
                buf.len()
                    .saturating_sub(usize::from(buf.last() == Some(&STREAM_HEADER[0]))),
            );
            if at > 0 {
                self.discarded += at as u64;
                self.rx.consume(at);
                continue;
            }
            let f = buf.first_chunk::<STREAM_FRAME_LEN>()?;
            if !modbus::crc_ok(f) {
                self.bad_crc += 1;
                self.discarded += 1;
                self.rx.consume(1);
                return Some(Err(Error::new(ErrorKind::Checksum, "ft300: stream frame")));
            }
            let mut raw = [0i16; 6];
            for (r, w) in raw.iter_mut().zip(f[2..14].chunks_exact(2)) {
                *r = le16(w, 0).unwrap_or(0) as i16;
            }
            self.rx.consume(STREAM_FRAME_LEN);
            self.frames += 1;
            return Some(Ok(Sample { raw }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_requests() {
        let mut b = [0u8; 64];
        let n = read_force_request().encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x09, 0x03, 0x00, 0xB4, 0x00, 0x06, 0x84, 0xA6]);
        let n = start_stream_request().encode(&mut b).unwrap();
        assert_eq!(
            &b[..n],
            &[0x09, 0x10, 0x01, 0x9A, 0x00, 0x01, 0x02, 0x02, 0x00, 0xCD, 0xCA]
        );
        let n = encode_stop_stream(&mut b).unwrap();
        assert_eq!(n, 50);
        assert!(b[..50].iter().all(|&x| x == 0xFF));
        assert!(encode_stop_stream(&mut b[..49]).is_err());
    }

    fn frame(s: &Sample) -> [u8; 16] {
        let mut b = [0u8; 16];
        s.encode_stream_frame(&mut b).unwrap();
        b
    }

    #[test]
    fn stream_frame_layout_and_scaling() {
        let s = Sample::from_si(&[1.0, -2.5, 30.0, 0.1, -0.002, 1.5]);
        assert_eq!(s.raw, [100, -250, 3000, 100, -2, 1500]);
        let b = frame(&s);
        assert_eq!(&b[..4], &[0x20, 0x4E, 100, 0]);
        assert_eq!(&b[4..6], &(-250i16).to_le_bytes());
        assert_eq!(u16::from_le_bytes([b[14], b[15]]), modbus::crc16(&b[..14]));
        assert_eq!(s.to_si(), [1.0, -2.5, 30.0, 0.1, -0.002, 1.5]);
        let regs = s.to_registers();
        assert_eq!(regs[1], 0xFF06);
        assert_eq!(Sample::from_registers(&regs).unwrap(), s);
        assert!(Sample::from_registers(&regs[..5]).is_err());
    }

    #[test]
    fn stream_resyncs_after_garbage_truncation_and_bad_crc() {
        let a = Sample {
            raw: [1, 2, 3, 4, 5, 6],
        };
        let b = Sample {
            raw: [-1, -2, -3, -4, -5, -6],
        };
        let mut d = StreamDecoder::<128>::new();
        let fa = frame(&a);
        let mut bad = frame(&b);
        bad[7] ^= 0x40;
        // garbage with a false header, a truncated frame, a bad frame, good ones
        d.feed(&[0x00, 0x20, 0x4E, 0x13, 0x20]);
        d.feed(&fa[..9]);
        d.feed(&bad);
        d.feed(&fa);
        d.feed(&frame(&b));
        let mut good = [Sample::default(); 4];
        let mut n = 0;
        let mut errs = 0;
        while let Some(r) = d.next_sample() {
            match r {
                Ok(s) => {
                    good[n] = s;
                    n += 1;
                }
                Err(e) => {
                    assert_eq!(e.kind(), ErrorKind::Checksum);
                    errs += 1;
                }
            }
        }
        assert_eq!(&good[..n], &[a, b]);
        assert!(
            errs >= 2,
            "the false header, the truncated and the bad frame"
        );
        assert_eq!(d.frames(), 2);
    }

    #[test]
    fn a_frame_split_across_feeds() {
        let s = Sample {
            raw: [0x204E, 0x4E20, 0, -1, 7, 9],
        };
        let f = frame(&s);
        let mut d = StreamDecoder::<32>::new();
        for chunk in f.chunks(3) {
            assert!(d.next_sample().is_none());
            d.feed(chunk);
        }
        assert_eq!(d.next_sample().unwrap().unwrap(), s);
        assert!(d.next_sample().is_none());
        assert_eq!(d.discarded(), 0);
    }
}
