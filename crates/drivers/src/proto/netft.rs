//! ATI Net F/T, Raw Data Transfer (RDT) over UDP port 49152, big-endian.
//!
//! A host sends an 8-byte [`Request`] (header `0x1234`, command, sample
//! count; 0 = stream without end); the sensor answers with 36-byte
//! [`Record`]s, several to a datagram in buffered mode. Each record carries
//! the RDT sequence number of its datagram, which the host checks with a
//! [`SequenceTracker`] to count lost and reordered datagrams, and the
//! sensor's own sample counter. Counts become newtons and newton-metres by
//! the counts-per-unit of the sensor's configuration ([`Scale`], read from
//! its `netftapi2.xml` by [`Scale::from_xml`] or given by the experiment).
//!
//! Source: ATI manual 9620-05-NET FT, section "RDT" (request and record
//! layouts, commands 0x0000, 0x0002, 0x0003, 0x0042); the same layouts are
//! used by ros-drivers/ati_netft_ros_driver and CameronDevine/NetFT.

use super::wire::array;
use crate::error::{Error, ErrorKind, Result};

/// The UDP port the sensor listens on.
pub const PORT: u16 = 49152;
/// First field of every request.
pub const HEADER: u16 = 0x1234;
/// Bytes in a request.
pub const REQUEST_LEN: usize = 8;
/// Bytes in a record.
pub const RECORD_LEN: usize = 36;

/// An RDT command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// 0x0000: stop streaming.
    Stop,
    /// 0x0002: start real-time streaming, one record per datagram.
    StartRealtime,
    /// 0x0003: start buffered streaming, several records per datagram.
    StartBuffered,
    /// 0x0004: start multi-unit streaming.
    StartMultiUnit,
    /// 0x0041: reset the threshold latch.
    ResetThresholdLatch,
    /// 0x0042: set the software bias (the sensor tares itself).
    SetSoftwareBias,
}

impl Command {
    /// The command's code on the wire.
    pub const fn code(self) -> u16 {
        match self {
            Command::Stop => 0x0000,
            Command::StartRealtime => 0x0002,
            Command::StartBuffered => 0x0003,
            Command::StartMultiUnit => 0x0004,
            Command::ResetThresholdLatch => 0x0041,
            Command::SetSoftwareBias => 0x0042,
        }
    }

    /// The command with code `code`.
    pub fn from_code(code: u16) -> Result<Self> {
        Ok(match code {
            0x0000 => Command::Stop,
            0x0002 => Command::StartRealtime,
            0x0003 => Command::StartBuffered,
            0x0004 => Command::StartMultiUnit,
            0x0041 => Command::ResetThresholdLatch,
            0x0042 => Command::SetSoftwareBias,
            _ => {
                return Err(Error::new(ErrorKind::Unsupported, "netft: request command")
                    .with_code(code as u32))
            }
        })
    }
}

/// A request from the host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Request {
    /// What to do.
    pub command: Command,
    /// Records to send; 0 = until told to stop.
    pub sample_count: u32,
}

impl Request {
    /// Stream without end.
    pub const fn start_streaming() -> Self {
        Self {
            command: Command::StartRealtime,
            sample_count: 0,
        }
    }

    /// Stop streaming.
    pub const fn stop() -> Self {
        Self {
            command: Command::Stop,
            sample_count: 0,
        }
    }

    /// Tare in the sensor.
    pub const fn bias() -> Self {
        Self {
            command: Command::SetSoftwareBias,
            sample_count: 0,
        }
    }

    /// Write the 8 request bytes to `out`; the number written.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        let mut b = [0u8; REQUEST_LEN];
        b[0..2].copy_from_slice(&HEADER.to_be_bytes());
        b[2..4].copy_from_slice(&self.command.code().to_be_bytes());
        b[4..8].copy_from_slice(&self.sample_count.to_be_bytes());
        super::put(out, &b, "netft: request")
    }

    /// A request from one datagram (the sensor's side).
    pub fn decode(datagram: &[u8]) -> Result<Self> {
        let b: &[u8; REQUEST_LEN] = datagram
            .try_into()
            .map_err(|_| Error::new(ErrorKind::Length, "netft: request"))?;
        if u16::from_be_bytes([b[0], b[1]]) != HEADER {
            return Err(Error::new(ErrorKind::Malformed, "netft: request header"));
        }
        Ok(Self {
            command: Command::from_code(u16::from_be_bytes([b[2], b[3]]))?,
            sample_count: u32::from_be_bytes([b[4], b[5], b[6], b[7]]),
        })
    }
}

/// One RDT record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Record {
    /// Sequence number of the datagram (detects loss and reordering).
    pub rdt_sequence: u32,
    /// The sensor's internal sample counter.
    pub ft_sequence: u32,
    /// Status word; non-zero is a fault (see the manual's status bits).
    pub status: u32,
    /// Raw counts `[Fx, Fy, Fz, Tx, Ty, Tz]`.
    pub counts: [i32; 6],
}

impl Record {
    /// Write the 36 record bytes to `out` (the sensor's side).
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        let mut b = [0u8; RECORD_LEN];
        b[0..4].copy_from_slice(&self.rdt_sequence.to_be_bytes());
        b[4..8].copy_from_slice(&self.ft_sequence.to_be_bytes());
        b[8..12].copy_from_slice(&self.status.to_be_bytes());
        for (dst, c) in b[12..].chunks_exact_mut(4).zip(&self.counts) {
            dst.copy_from_slice(&c.to_be_bytes());
        }
        super::put(out, &b, "netft: record")
    }

    /// A record from exactly 36 bytes.
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let b: &[u8; RECORD_LEN] = bytes
            .try_into()
            .map_err(|_| Error::new(ErrorKind::Length, "netft: record"))?;
        // `b` holds 36 bytes: the fallback is never taken
        let word = |at: usize| u32::from_be_bytes(array(b, at).unwrap_or([0; 4]));
        Ok(Self {
            rdt_sequence: word(0),
            ft_sequence: word(4),
            status: word(8),
            counts: core::array::from_fn(|i| word(12 + 4 * i) as i32),
        })
    }

    /// The record, or [`ErrorKind::Device`] with the status word if the
    /// sensor reports a fault.
    pub fn healthy(self) -> Result<Self> {
        if self.status == 0 {
            Ok(self)
        } else {
            Err(Error::new(ErrorKind::Device, "netft: record status").with_code(self.status))
        }
    }
}

/// The records of one datagram: one in real-time mode, several in buffered
/// mode. A datagram whose length is not a whole number of records is
/// refused whole.
pub fn records(datagram: &[u8]) -> Result<impl Iterator<Item = Record> + '_> {
    if datagram.is_empty() || datagram.len() % RECORD_LEN != 0 {
        return Err(Error::new(ErrorKind::Length, "netft: datagram"));
    }
    Ok(datagram
        .chunks_exact(RECORD_LEN)
        .filter_map(|c| Record::decode(c).ok()))
}

/// What a record's RDT sequence number says about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// The first record seen.
    First,
    /// The next one expected.
    InOrder,
    /// Newer than expected: `lost` datagrams were skipped (so far: a late
    /// one may still come).
    Gap {
        /// Datagrams missing between the last and this one.
        lost: u32,
    },
    /// Older than the newest seen: reordered on the way, stale now.
    Late,
    /// The same number as the newest seen.
    Duplicate,
}

impl Arrival {
    /// The record is newer than every one before it (use it).
    pub fn is_fresh(self) -> bool {
        matches!(
            self,
            Arrival::First | Arrival::InOrder | Arrival::Gap { .. }
        )
    }
}

/// Loss and reordering counts from RDT sequence numbers (which wrap at
/// 2^32: a number up to 2^31 ahead is newer, anything else older).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SequenceTracker {
    newest: Option<u32>,
    /// Records accepted as fresh.
    pub received: u64,
    /// Datagrams never seen (skipped numbers minus those that came late).
    pub lost: u64,
    /// Records that came after a newer one.
    pub late: u64,
    /// Records that repeated the newest number.
    pub duplicates: u64,
}

impl SequenceTracker {
    /// Nothing seen.
    pub const fn new() -> Self {
        Self {
            newest: None,
            received: 0,
            lost: 0,
            late: 0,
            duplicates: 0,
        }
    }

    /// Classify `seq` and update the counts.
    pub fn observe(&mut self, seq: u32) -> Arrival {
        let Some(newest) = self.newest else {
            self.newest = Some(seq);
            self.received += 1;
            return Arrival::First;
        };
        let ahead = seq.wrapping_sub(newest) as i32;
        if ahead == 0 {
            self.duplicates += 1;
            Arrival::Duplicate
        } else if ahead < 0 {
            self.late += 1;
            // it was counted lost when the gap opened
            self.lost = self.lost.saturating_sub(1);
            Arrival::Late
        } else {
            self.newest = Some(seq);
            self.received += 1;
            if ahead == 1 {
                Arrival::InOrder
            } else {
                let lost = (ahead - 1) as u32;
                self.lost += lost as u64;
                Arrival::Gap { lost }
            }
        }
    }

    /// The newest sequence number seen.
    pub fn newest(&self) -> Option<u32> {
        self.newest
    }
}

/// Force units of `scfgfu` in the sensor's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceUnit {
    /// Pound-force.
    Lbf,
    /// Newton.
    N,
    /// Kilopound-force.
    Klbf,
    /// Kilonewton.
    KN,
    /// Kilogram-force.
    Kgf,
    /// Gram-force.
    Gf,
}

impl ForceUnit {
    /// Newtons in one unit.
    pub fn newtons(self) -> f64 {
        const LBF: f64 = 4.448_221_615_260_5;
        const G: f64 = 9.806_65;
        match self {
            ForceUnit::Lbf => LBF,
            ForceUnit::N => 1.0,
            ForceUnit::Klbf => 1000.0 * LBF,
            ForceUnit::KN => 1000.0,
            ForceUnit::Kgf => G,
            ForceUnit::Gf => G / 1000.0,
        }
    }

    /// From the unit's name in the XML (`lbf`, `N`, `klbf`, `kN`, `kgf`, `gf`).
    pub fn from_name(name: &str) -> Result<Self> {
        Ok(match name {
            "lbf" => ForceUnit::Lbf,
            "N" => ForceUnit::N,
            "klbf" => ForceUnit::Klbf,
            "kN" => ForceUnit::KN,
            "kgf" => ForceUnit::Kgf,
            "gf" => ForceUnit::Gf,
            _ => {
                return Err(Error::new(
                    ErrorKind::Malformed,
                    "netft: scfgfu (force unit)",
                ))
            }
        })
    }
}

/// Torque units of `scfgtu` in the sensor's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueUnit {
    /// Pound-force inch.
    LbfIn,
    /// Pound-force foot.
    LbfFt,
    /// Newton metre.
    Nm,
    /// Newton millimetre.
    Nmm,
    /// Kilogram-force centimetre.
    KgfCm,
    /// Kilonewton metre.
    KNm,
}

impl TorqueUnit {
    /// Newton-metres in one unit.
    pub fn newton_metres(self) -> f64 {
        const LBF: f64 = 4.448_221_615_260_5;
        match self {
            TorqueUnit::LbfIn => LBF * 0.0254,
            TorqueUnit::LbfFt => LBF * 0.3048,
            TorqueUnit::Nm => 1.0,
            TorqueUnit::Nmm => 0.001,
            TorqueUnit::KgfCm => 9.806_65 * 0.01,
            TorqueUnit::KNm => 1000.0,
        }
    }

    /// From the unit's name in the XML (`lbf-in`, `lbf-ft`, `N-m`, `N-mm`,
    /// `kgf-cm`, `kN-m`).
    pub fn from_name(name: &str) -> Result<Self> {
        Ok(match name {
            "lbf-in" => TorqueUnit::LbfIn,
            "lbf-ft" => TorqueUnit::LbfFt,
            "N-m" | "Nm" => TorqueUnit::Nm,
            "N-mm" | "Nmm" => TorqueUnit::Nmm,
            "kgf-cm" => TorqueUnit::KgfCm,
            "kN-m" => TorqueUnit::KNm,
            _ => {
                return Err(Error::new(
                    ErrorKind::Malformed,
                    "netft: scfgtu (torque unit)",
                ))
            }
        })
    }
}

/// Counts per unit, with the units: how raw counts become SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Counts per force unit (`cfgcpf`).
    pub counts_per_force: f64,
    /// Counts per torque unit (`cfgcpt`).
    pub counts_per_torque: f64,
    /// The force unit (`scfgfu`).
    pub force_unit: ForceUnit,
    /// The torque unit (`scfgtu`).
    pub torque_unit: TorqueUnit,
}

impl Scale {
    /// Counts per newton and per newton-metre; both must be positive.
    pub fn si(counts_per_newton: f64, counts_per_newton_metre: f64) -> Result<Self> {
        Self {
            counts_per_force: counts_per_newton,
            counts_per_torque: counts_per_newton_metre,
            force_unit: ForceUnit::N,
            torque_unit: TorqueUnit::Nm,
        }
        .checked()
    }

    fn checked(self) -> Result<Self> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !ok(self.counts_per_force) {
            return Err(Error::new(
                ErrorKind::Config,
                "netft: cfgcpf (counts per force unit) must be positive",
            ));
        }
        if !ok(self.counts_per_torque) {
            return Err(Error::new(
                ErrorKind::Config,
                "netft: cfgcpt (counts per torque unit) must be positive",
            ));
        }
        Ok(self)
    }

    /// From the sensor's `netftapi2.xml`: the elements `cfgcpf`, `cfgcpt`,
    /// `scfgfu` and `scfgtu` (other elements are ignored).
    pub fn from_xml(xml: &str) -> Result<Self> {
        let number = |tag: &'static str, context: &'static str| -> Result<f64> {
            element(xml, tag)
                .ok_or(Error::new(ErrorKind::Malformed, context))?
                .trim()
                .parse::<f64>()
                .map_err(|_| Error::new(ErrorKind::Malformed, context))
        };
        let unit = |tag: &str, context: &'static str| -> Result<&str> {
            element(xml, tag)
                .map(str::trim)
                .ok_or(Error::new(ErrorKind::Malformed, context))
        };
        Self {
            counts_per_force: number("cfgcpf", "netft xml: cfgcpf")?,
            counts_per_torque: number("cfgcpt", "netft xml: cfgcpt")?,
            force_unit: ForceUnit::from_name(unit("scfgfu", "netft xml: scfgfu")?)?,
            torque_unit: TorqueUnit::from_name(unit("scfgtu", "netft xml: scfgtu")?)?,
        }
        .checked()
    }

    /// `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N·m.
    pub fn to_si(&self, counts: &[i32; 6]) -> [f64; 6] {
        let f = self.force_unit.newtons() / self.counts_per_force;
        let t = self.torque_unit.newton_metres() / self.counts_per_torque;
        let mut out = [0.0; 6];
        for (i, (o, c)) in out.iter_mut().zip(counts).enumerate() {
            *o = *c as f64 * if i < 3 { f } else { t };
        }
        out
    }

    /// Counts for `[Fx, Fy, Fz, Tx, Ty, Tz]` in N and N·m (rounded, and
    /// saturated at the i32 range): what a sensor would send.
    pub fn to_counts(&self, si: &[f64; 6]) -> [i32; 6] {
        let f = self.counts_per_force / self.force_unit.newtons();
        let t = self.counts_per_torque / self.torque_unit.newton_metres();
        let mut out = [0i32; 6];
        for (i, (o, v)) in out.iter_mut().zip(si).enumerate() {
            let c = v * if i < 3 { f } else { t };
            // `as` saturates and maps NaN to 0
            *o = if c >= 0.0 { c + 0.5 } else { c - 0.5 } as i32;
        }
        out
    }
}

/// The text of the first `<tag>...</tag>` in `xml`.
fn element<'a>(xml: &'a str, tag: &str) -> Option<&'a str> {
    let mut rest = xml;
    loop {
        let open = rest.find('<')?;
        rest = &rest[open + 1..];
        let name_end = rest.find('>')?;
        let name = &rest[..name_end];
        if name == tag {
            let body = &rest[name_end + 1..];
            let close = body.find("</")?;
            let after = &body[close + 2..];
            if after.strip_prefix(tag)?.trim_start().starts_with('>') {
                return Some(&body[..close]);
            }
            return None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_request_bytes_as_in_the_manual() {
        let mut b = [0u8; 16];
        let n = Request::start_streaming().encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x12, 0x34, 0x00, 0x02, 0, 0, 0, 0]);
        let n = Request::bias().encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x12, 0x34, 0x00, 0x42, 0, 0, 0, 0]);
        let n = Request {
            command: Command::StartBuffered,
            sample_count: 1000,
        }
        .encode(&mut b)
        .unwrap();
        assert_eq!(&b[..n], &[0x12, 0x34, 0x00, 0x03, 0, 0, 0x03, 0xE8]);
        assert_eq!(Request::decode(&b[..n]).unwrap().sample_count, 1000);
    }

    #[test]
    fn request_errors() {
        let mut small = [0u8; 7];
        assert_eq!(
            Request::stop().encode(&mut small).unwrap_err().kind(),
            ErrorKind::BufferTooSmall
        );
        assert_eq!(
            Request::decode(&[0x12, 0x34, 0, 2]).unwrap_err().kind(),
            ErrorKind::Length
        );
        assert_eq!(
            Request::decode(&[0x43, 0x21, 0, 2, 0, 0, 0, 0])
                .unwrap_err()
                .kind(),
            ErrorKind::Malformed
        );
        let e = Request::decode(&[0x12, 0x34, 0, 0x99, 0, 0, 0, 0]).unwrap_err();
        assert_eq!((e.kind(), e.code()), (ErrorKind::Unsupported, Some(0x99)));
    }

    fn record_bytes() -> [u8; 36] {
        // rdt 7, ft 1000, status 0, Fx=1_000_000 Fy=-1 Fz=0 Tx=2 Ty=-2_000_000 Tz=3
        let mut b = [0u8; 36];
        b[0..4].copy_from_slice(&[0, 0, 0, 7]);
        b[4..8].copy_from_slice(&[0, 0, 0x03, 0xE8]);
        b[12..16].copy_from_slice(&[0x00, 0x0F, 0x42, 0x40]);
        b[16..20].copy_from_slice(&[0xFF, 0xFF, 0xFF, 0xFF]);
        b[24..28].copy_from_slice(&[0, 0, 0, 2]);
        b[28..32].copy_from_slice(&[0xFF, 0xE1, 0x7B, 0x80]);
        b[32..36].copy_from_slice(&[0, 0, 0, 3]);
        b
    }

    #[test]
    fn record_from_bytes_and_back() {
        let b = record_bytes();
        let r = Record::decode(&b).unwrap();
        assert_eq!(r.rdt_sequence, 7);
        assert_eq!(r.ft_sequence, 1000);
        assert_eq!(r.counts, [1_000_000, -1, 0, 2, -2_000_000, 3]);
        let mut out = [0u8; 36];
        r.encode(&mut out).unwrap();
        assert_eq!(out, b);
        assert!(r.healthy().is_ok());
    }

    #[test]
    fn truncated_and_oversized_datagrams_are_refused() {
        let b = record_bytes();
        assert_eq!(records(&b[..35]).err().unwrap().kind(), ErrorKind::Length);
        assert_eq!(records(&[]).err().unwrap().kind(), ErrorKind::Length);
        let mut two = [0u8; 73];
        two[..36].copy_from_slice(&b);
        two[36..72].copy_from_slice(&b);
        assert_eq!(records(&two).err().unwrap().kind(), ErrorKind::Length);
        assert_eq!(records(&two[..72]).unwrap().count(), 2);
    }

    #[test]
    fn fault_status_is_a_device_error() {
        let mut b = record_bytes();
        b[8..12].copy_from_slice(&[0x80, 0, 0, 0x01]);
        let e = Record::decode(&b).unwrap().healthy().unwrap_err();
        assert_eq!((e.kind(), e.code()), (ErrorKind::Device, Some(0x8000_0001)));
    }

    #[test]
    fn sequence_loss_reordering_duplicates_and_wrap() {
        let mut t = SequenceTracker::new();
        assert_eq!(t.observe(10), Arrival::First);
        assert_eq!(t.observe(11), Arrival::InOrder);
        assert_eq!(t.observe(14), Arrival::Gap { lost: 2 });
        assert_eq!(t.lost, 2);
        assert_eq!(t.observe(12), Arrival::Late);
        assert!(!Arrival::Late.is_fresh());
        assert_eq!((t.lost, t.late), (1, 1));
        assert_eq!(t.observe(14), Arrival::Duplicate);
        assert_eq!(t.observe(15), Arrival::InOrder);
        assert_eq!(t.received, 4);

        let mut w = SequenceTracker::new();
        w.observe(u32::MAX - 1);
        assert_eq!(w.observe(u32::MAX), Arrival::InOrder);
        assert_eq!(w.observe(0), Arrival::InOrder);
        assert_eq!(w.observe(2), Arrival::Gap { lost: 1 });
        assert_eq!(w.observe(u32::MAX), Arrival::Late);
    }

    const XML: &str = r#"<?xml version="1.0"?>
<netft><cfgcpf>1000000</cfgcpf><cfgcpt>1000000</cfgcpt>
<scfgfu>N</scfgfu><scfgtu>N-m</scfgtu><cfgcpfx>1</cfgcpfx></netft>"#;

    #[test]
    fn scale_from_the_sensor_xml() {
        let s = Scale::from_xml(XML).unwrap();
        assert_eq!(s.counts_per_force, 1.0e6);
        let si = s.to_si(&[1_000_000, -500_000, 0, 2_000_000, 0, -1]);
        assert_eq!(si, [1.0, -0.5, 0.0, 2.0, 0.0, -1.0e-6]);
        assert_eq!(s.to_counts(&si), [1_000_000, -500_000, 0, 2_000_000, 0, -1]);

        let lbf = XML.replace(">N<", ">lbf<").replace(">N-m<", ">lbf-in<");
        let s = Scale::from_xml(&lbf).unwrap();
        let si = s.to_si(&[1_000_000, 0, 0, 1_000_000, 0, 0]);
        assert!((si[0] - 4.448_221_615_260_5).abs() < 1e-12);
        assert!((si[3] - 0.112_984_829_027_6).abs() < 1e-12);
    }

    #[test]
    fn bad_xml_names_the_element() {
        let e = Scale::from_xml("<netft><cfgcpt>1</cfgcpt></netft>").unwrap_err();
        assert_eq!(e.context(), "netft xml: cfgcpf");
        let e = Scale::from_xml(&XML.replace("1000000</cfgcpt>", "0</cfgcpt>")).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Config);
        let e = Scale::from_xml(&XML.replace(">N<", ">furlong<")).unwrap_err();
        assert_eq!(e.context(), "netft: scfgfu (force unit)");
        assert!(Scale::si(-1.0, 1.0).is_err());
    }
}
