//! CANopen (CiA 301): NMT, heartbeat, SYNC, emergency, expedited SDO and
//! PDO mapping, as frames ([`Frame`]) any CAN transport carries.
//!
//! | object | COB-ID |
//! | --- | --- |
//! | NMT `[command, node]` | 0x000 |
//! | SYNC | 0x080 |
//! | EMCY | 0x080 + node |
//! | TPDO1..4 | 0x180, 0x280, 0x380, 0x480 + node |
//! | RPDO1..4 | 0x200, 0x300, 0x400, 0x500 + node |
//! | SDO request / response | 0x600 / 0x580 + node |
//! | heartbeat `[state]` | 0x700 + node |
//!
//! Source: CiA 301 v4.2 (object dictionary entries 0x1017, 0x1400, 0x1600,
//! 0x1800, 0x1A00; SDO command specifiers; abort codes); the python
//! `canopen` package implements the same (canopen/sdo, canopen/nmt.py).

use super::slcan::{Frame, Id};
use super::wire::Writer;
use crate::error::{Error, ErrorKind, Result};

/// COB-ID of SYNC.
pub const SYNC_ID: u16 = 0x080;

fn frame(id: u16, data: &[u8]) -> Frame {
    // ids below are built from node ids checked to be 1..=127
    Frame::new(id & 0x7FF, data).unwrap_or(Frame {
        id: Id::Standard(0),
        remote: false,
        dlc: 0,
        data: [0; 8],
        timestamp_ms: None,
    })
}

/// A node id, 1 to 127.
pub fn node_id(node: u8) -> Result<u8> {
    if (1..=127).contains(&node) {
        Ok(node)
    } else {
        Err(Error::new(ErrorKind::Config, "canopen: node id must be 1..127").with_code(node as u32))
    }
}

/// An NMT command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtCommand {
    /// 0x01: to operational.
    Start,
    /// 0x02: to stopped.
    Stop,
    /// 0x80: to pre-operational.
    PreOperational,
    /// 0x81: reset the application.
    ResetNode,
    /// 0x82: reset communication.
    ResetCommunication,
}

impl NmtCommand {
    /// The command byte.
    pub const fn code(self) -> u8 {
        match self {
            NmtCommand::Start => 0x01,
            NmtCommand::Stop => 0x02,
            NmtCommand::PreOperational => 0x80,
            NmtCommand::ResetNode => 0x81,
            NmtCommand::ResetCommunication => 0x82,
        }
    }
}

/// The NMT frame commanding `node` (0: all nodes).
pub fn nmt(command: NmtCommand, node: u8) -> Frame {
    frame(0x000, &[command.code(), node])
}

/// An NMT frame: command and node (0: all).
pub fn parse_nmt(f: &Frame) -> Result<(NmtCommand, u8)> {
    const C: &str = "canopen: NMT";
    if f.standard_id() != Some(0) || f.remote {
        return Err(Error::new(ErrorKind::UnexpectedReply, C));
    }
    let [cmd, node] = f.data() else {
        return Err(Error::new(ErrorKind::Length, C));
    };
    let c = match cmd {
        0x01 => NmtCommand::Start,
        0x02 => NmtCommand::Stop,
        0x80 => NmtCommand::PreOperational,
        0x81 => NmtCommand::ResetNode,
        0x82 => NmtCommand::ResetCommunication,
        _ => return Err(Error::new(ErrorKind::Malformed, C).with_code(*cmd as u32)),
    };
    Ok((c, *node))
}

/// A node's NMT state, as its heartbeat reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtState {
    /// 0x00: just booted.
    BootUp,
    /// 0x04.
    Stopped,
    /// 0x05.
    Operational,
    /// 0x7F.
    PreOperational,
}

impl NmtState {
    /// The heartbeat byte.
    pub const fn code(self) -> u8 {
        match self {
            NmtState::BootUp => 0x00,
            NmtState::Stopped => 0x04,
            NmtState::Operational => 0x05,
            NmtState::PreOperational => 0x7F,
        }
    }
}

/// The heartbeat frame of `node` in `state`.
pub fn heartbeat(node: u8, state: NmtState) -> Frame {
    frame(0x700 + node as u16, &[state.code()])
}

/// A heartbeat frame: node and state (the toggle bit, bit 7, ignored).
pub fn parse_heartbeat(f: &Frame) -> Result<(u8, NmtState)> {
    const C: &str = "canopen: heartbeat";
    let id = f.standard_id().unwrap_or(0);
    if !(0x701..=0x77F).contains(&id) || f.remote {
        return Err(Error::new(ErrorKind::UnexpectedReply, C));
    }
    let [s] = f.data() else {
        return Err(Error::new(ErrorKind::Length, C));
    };
    let state = match s & 0x7F {
        0x00 => NmtState::BootUp,
        0x04 => NmtState::Stopped,
        0x05 => NmtState::Operational,
        0x7F => NmtState::PreOperational,
        _ => return Err(Error::new(ErrorKind::Malformed, C).with_code(*s as u32)),
    };
    Ok(((id - 0x700) as u8, state))
}

/// The SYNC frame (no counter).
pub fn sync() -> Frame {
    frame(SYNC_ID, &[])
}

/// An emergency message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Emergency {
    /// The node that sent it.
    pub node: u8,
    /// Error code (0x0000: error reset / no error).
    pub code: u16,
    /// Error register (object 0x1001).
    pub register: u8,
}

impl Emergency {
    /// The EMCY frame.
    pub fn encode(&self) -> Frame {
        let [c0, c1] = self.code.to_le_bytes();
        frame(
            0x080 + self.node as u16,
            &[c0, c1, self.register, 0, 0, 0, 0, 0],
        )
    }

    /// From an EMCY frame.
    pub fn decode(f: &Frame) -> Result<Self> {
        const C: &str = "canopen: emergency";
        let id = f.standard_id().unwrap_or(0);
        if !(0x081..=0x0FF).contains(&id) {
            return Err(Error::new(ErrorKind::UnexpectedReply, C));
        }
        let Ok(d) = <&[u8; 8]>::try_from(f.data()) else {
            return Err(Error::new(ErrorKind::Length, C));
        };
        Ok(Self {
            node: (id - 0x080) as u8,
            code: u16::from_le_bytes([d[0], d[1]]),
            register: d[2],
        })
    }
}

/// An object dictionary address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Address {
    /// Index.
    pub index: u16,
    /// Subindex.
    pub sub: u8,
}

/// `Address { index, sub }`.
pub const fn addr(index: u16, sub: u8) -> Address {
    Address { index, sub }
}

/// SDO abort: object does not exist.
pub const ABORT_NO_OBJECT: u32 = 0x0602_0000;
/// SDO abort: subindex does not exist.
pub const ABORT_NO_SUBINDEX: u32 = 0x0609_0011;
/// SDO abort: data length does not match.
pub const ABORT_LENGTH: u32 = 0x0607_0010;
/// SDO abort: attempt to write a read-only object.
pub const ABORT_READ_ONLY: u32 = 0x0601_0002;
/// SDO abort: command specifier not valid or unknown.
pub const ABORT_COMMAND: u32 = 0x0504_0001;
/// SDO abort: value range of parameter exceeded.
pub const ABORT_VALUE_RANGE: u32 = 0x0609_0030;

/// An expedited SDO request, as a client sends it and a server decodes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoRequest {
    /// Read (upload) an object.
    Upload(Address),
    /// Write (download) 1 to 4 bytes.
    Download {
        /// Where.
        at: Address,
        /// How many bytes, 1 to 4.
        len: u8,
        /// The value, little-endian in the first `len` bytes.
        data: [u8; 4],
    },
    /// Abort a transfer.
    Abort {
        /// Of which object.
        at: Address,
        /// Why.
        code: u32,
    },
}

impl SdoRequest {
    /// Write `value`'s `len` low bytes (1 to 4) to `at`.
    pub fn download(at: Address, value: u32, len: u8) -> Result<Self> {
        if !(1..=4).contains(&len) {
            return Err(Error::new(
                ErrorKind::Malformed,
                "canopen: SDO download length must be 1..4",
            ));
        }
        Ok(SdoRequest::Download {
            at,
            len,
            data: value.to_le_bytes(),
        })
    }

    /// The request frame to `node`.
    pub fn encode(&self, node: u8) -> Frame {
        let mut d = [0u8; 8];
        let at = match self {
            SdoRequest::Upload(at) => {
                d[0] = 0x40;
                at
            }
            SdoRequest::Download { at, len, data } => {
                // ccs 1, expedited, size indicated, n = 4 - len (a `len`
                // over 4, which `download` refuses, is sent as 4 bytes)
                d[0] = 0x23 | (4u8.saturating_sub(*len) << 2);
                d[4..8].copy_from_slice(data);
                for b in d[4..].iter_mut().skip(*len as usize) {
                    *b = 0;
                }
                at
            }
            SdoRequest::Abort { at, code } => {
                d[0] = 0x80;
                d[4..8].copy_from_slice(&code.to_le_bytes());
                at
            }
        };
        d[1..3].copy_from_slice(&at.index.to_le_bytes());
        d[3] = at.sub;
        frame(0x600 + node as u16, &d)
    }

    /// From a request frame to `node` (the server's side). A segmented or
    /// block transfer is [`ErrorKind::Unsupported`], with the address in
    /// the code (index << 8 | sub) so the server can abort it.
    pub fn decode(f: &Frame, node: u8) -> Result<Self> {
        const C: &str = "canopen: SDO request";
        if f.standard_id() != Some(0x600 + node as u16) {
            return Err(Error::new(ErrorKind::UnexpectedReply, C));
        }
        let Ok(d) = <&[u8; 8]>::try_from(f.data()) else {
            return Err(Error::new(ErrorKind::Length, C));
        };
        let at = addr(u16::from_le_bytes([d[1], d[2]]), d[3]);
        let cs = d[0];
        match cs >> 5 {
            2 if cs == 0x40 => Ok(SdoRequest::Upload(at)),
            1 if cs & 0x02 != 0 => {
                let len = if cs & 0x01 != 0 {
                    4 - ((cs >> 2) & 0x03)
                } else {
                    4
                };
                let mut data = [0u8; 4];
                for (v, b) in data.iter_mut().zip(&d[4..]).take(len as usize) {
                    *v = *b;
                }
                Ok(SdoRequest::Download { at, len, data })
            }
            4 if cs == 0x80 => Ok(SdoRequest::Abort {
                at,
                code: u32::from_le_bytes([d[4], d[5], d[6], d[7]]),
            }),
            _ => Err(Error::new(ErrorKind::Unsupported, C)
                .with_code((at.index as u32) << 8 | at.sub as u32)),
        }
    }
}

/// An SDO response, as a server sends it and a client decodes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdoResponse {
    /// The object's value, 1 to 4 bytes (`len` 4 when the server did not
    /// indicate the size).
    Uploaded {
        /// Which object.
        at: Address,
        /// Bytes used.
        len: u8,
        /// Little-endian.
        data: [u8; 4],
    },
    /// The write was done.
    Downloaded(Address),
    /// The server refused.
    Abort {
        /// Which object.
        at: Address,
        /// Why (0x06020000: no such object, ...).
        code: u32,
    },
}

impl SdoResponse {
    /// The response frame from `node`.
    pub fn encode(&self, node: u8) -> Frame {
        let mut d = [0u8; 8];
        let at = match self {
            SdoResponse::Uploaded { at, len, data } => {
                let len = (*len).clamp(1, 4);
                d[0] = 0x43 | ((4 - len) << 2);
                for (b, v) in d[4..].iter_mut().zip(data).take(len as usize) {
                    *b = *v;
                }
                at
            }
            SdoResponse::Downloaded(at) => {
                d[0] = 0x60;
                at
            }
            SdoResponse::Abort { at, code } => {
                d[0] = 0x80;
                d[4..8].copy_from_slice(&code.to_le_bytes());
                at
            }
        };
        d[1..3].copy_from_slice(&at.index.to_le_bytes());
        d[3] = at.sub;
        frame(0x580 + node as u16, &d)
    }

    /// From a response frame of `node`.
    pub fn decode(f: &Frame, node: u8) -> Result<Self> {
        const C: &str = "canopen: SDO response";
        if f.standard_id() != Some(0x580 + node as u16) {
            return Err(Error::new(ErrorKind::UnexpectedReply, C));
        }
        let Ok(d) = <&[u8; 8]>::try_from(f.data()) else {
            return Err(Error::new(ErrorKind::Length, C));
        };
        let at = addr(u16::from_le_bytes([d[1], d[2]]), d[3]);
        let cs = d[0];
        match cs >> 5 {
            2 if cs & 0x02 != 0 => {
                let len = if cs & 0x01 != 0 {
                    4 - ((cs >> 2) & 0x03)
                } else {
                    4
                };
                let mut data = [0u8; 4];
                for (v, b) in data.iter_mut().zip(&d[4..]).take(len as usize) {
                    *v = *b;
                }
                Ok(SdoResponse::Uploaded { at, len, data })
            }
            2 => Err(Error::new(
                ErrorKind::Unsupported,
                "canopen: segmented SDO upload",
            )),
            3 if cs == 0x60 => Ok(SdoResponse::Downloaded(at)),
            4 if cs == 0x80 => Ok(SdoResponse::Abort {
                at,
                code: u32::from_le_bytes([d[4], d[5], d[6], d[7]]),
            }),
            _ => Err(Error::new(ErrorKind::Malformed, C).with_code(cs as u32)),
        }
    }
}

/// An SDO client's one transfer at a time: it checks that a response
/// answers the request pending (same object, matching kind).
#[derive(Debug, Clone, Copy, Default)]
pub struct SdoClient {
    node: u8,
    pending: Option<SdoRequest>,
}

impl SdoClient {
    /// For the server at `node` (1..127).
    pub fn new(node: u8) -> Result<Self> {
        Ok(Self {
            node: node_id(node)?,
            pending: None,
        })
    }

    /// The node served.
    pub fn node(&self) -> u8 {
        self.node
    }

    /// The frame for `request`, now pending.
    pub fn request(&mut self, request: SdoRequest) -> Frame {
        self.pending = Some(request);
        request.encode(self.node)
    }

    /// A transfer is under way.
    pub fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Forget the transfer (after a timeout).
    pub fn cancel(&mut self) {
        self.pending = None;
    }

    /// Feed a received frame. `None`: not this server's SDO response.
    /// `Some(Ok(value))`: the transfer ended (the value read, or 0 for a
    /// write). `Some(Err)`: an abort ([`ErrorKind::Device`], the abort code),
    /// or a response to another request.
    pub fn on_frame(&mut self, f: &Frame) -> Option<Result<u32>> {
        if f.standard_id() != Some(0x580 + self.node as u16) {
            return None;
        }
        let pending = self.pending?;
        let r = SdoResponse::decode(f, self.node);
        self.pending = None;
        let want = match pending {
            SdoRequest::Upload(a)
            | SdoRequest::Download { at: a, .. }
            | SdoRequest::Abort { at: a, .. } => a,
        };
        Some(match (pending, r) {
            (_, Err(e)) => Err(e),
            (_, Ok(SdoResponse::Abort { at, code })) if at == want => {
                Err(Error::new(ErrorKind::Device, "canopen: SDO abort").with_code(code))
            }
            (SdoRequest::Upload(_), Ok(SdoResponse::Uploaded { at, data, .. })) if at == want => {
                Ok(u32::from_le_bytes(data))
            }
            (SdoRequest::Download { .. }, Ok(SdoResponse::Downloaded(at))) if at == want => Ok(0),
            _ => Err(Error::new(
                ErrorKind::UnexpectedReply,
                "canopen: SDO response to another request",
            )),
        })
    }
}

/// One PDO mapping entry: an object and its width in bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mapped {
    /// The object.
    pub at: Address,
    /// Bits: 8, 16 or 32.
    pub bits: u8,
}

impl Mapped {
    /// The mapping object's value: `index << 16 | sub << 8 | bits`.
    pub const fn encode(&self) -> u32 {
        (self.at.index as u32) << 16 | (self.at.sub as u32) << 8 | self.bits as u32
    }

    /// From a mapping object's value.
    pub fn decode(v: u32) -> Result<Self> {
        let bits = (v & 0xFF) as u8;
        if !matches!(bits, 8 | 16 | 32) {
            return Err(
                Error::new(ErrorKind::Malformed, "canopen: PDO mapping width").with_code(v),
            );
        }
        Ok(Self {
            at: addr((v >> 16) as u16, (v >> 8) as u8),
            bits,
        })
    }
}

/// A PDO layout: up to 8 objects in 64 bits, packed little-endian in
/// order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PdoMap {
    entries: [Option<Mapped>; 8],
    len: usize,
    bytes: usize,
}

impl PdoMap {
    /// From its entries (byte-wide objects only; 64 bits at most).
    pub fn new(entries: &[Mapped]) -> Result<Self> {
        let mut m = Self {
            entries: [None; 8],
            len: 0,
            bytes: 0,
        };
        if entries.len() > 8 {
            return Err(Error::new(
                ErrorKind::Config,
                "canopen: more than 8 objects in a PDO",
            ));
        }
        // `entries` has at most 8 entries, as `m.entries` slots
        for (slot, e) in m.entries.iter_mut().zip(entries) {
            Mapped::decode(e.encode())?;
            m.bytes += e.bits as usize / 8;
            if m.bytes > 8 {
                return Err(Error::new(ErrorKind::Config, "canopen: PDO over 64 bits"));
            }
            *slot = Some(*e);
            m.len += 1;
        }
        Ok(m)
    }

    /// The entries.
    pub fn entries(&self) -> impl Iterator<Item = Mapped> + '_ {
        self.entries.iter().take(self.len).flatten().copied()
    }

    /// Bytes in the PDO.
    pub fn bytes(&self) -> usize {
        self.bytes
    }

    /// The PDO frame with COB-ID `cob_id` carrying `values` (one per entry,
    /// truncated to the entry's width).
    pub fn pack(&self, cob_id: u16, values: &[u32]) -> Result<Frame> {
        if values.len() != self.len {
            return Err(Error::new(ErrorKind::Length, "canopen: PDO values"));
        }
        let mut d = [0u8; 8];
        // the entries are 1, 2 or 4 bytes wide, 8 at most in all (`new`):
        // the writer's error is never returned
        let mut w = Writer::new(&mut d, "canopen: PDO over 64 bits");
        for (e, v) in self.entries().zip(values) {
            let n = e.bits as usize / 8;
            w.put(v.to_le_bytes().get(..n).unwrap_or(&[]))?;
        }
        Frame::new(cob_id, w.written()).ok_or(Error::new(ErrorKind::Config, "canopen: PDO COB-ID"))
    }

    /// The values of a PDO frame (unsigned, zero-extended), into `out`.
    pub fn unpack(&self, f: &Frame, out: &mut [u32]) -> Result<()> {
        if f.data().len() != self.bytes || out.len() < self.len {
            return Err(Error::new(ErrorKind::Length, "canopen: PDO length"));
        }
        let mut d = f.data();
        for (e, o) in self.entries().zip(out.iter_mut()) {
            let n = e.bits as usize / 8;
            let (field, rest) = d
                .split_at_checked(n)
                .ok_or(Error::new(ErrorKind::Length, "canopen: PDO length"))?;
            let mut w = [0u8; 4];
            for (b, v) in w.iter_mut().zip(field) {
                *b = *v;
            }
            *o = u32::from_le_bytes(w);
            d = rest;
        }
        Ok(())
    }
}

/// The SDO writes that give PDO number `pdo` (1..4, receive or transmit)
/// the layout `map`, with transmission type `transmission` (1: on every
/// SYNC; 0xFF: device-specific event), in the order CiA 301 asks: disable
/// the PDO, clear its mapping, write the entries, set their count, set the
/// transmission type, enable the PDO. At most 14 writes; the number is
/// returned with them.
pub fn pdo_config(
    node: u8,
    pdo: u8,
    receive: bool,
    map: &PdoMap,
    transmission: u8,
) -> Result<([SdoRequest; 14], usize)> {
    if !(1..=4).contains(&pdo) {
        return Err(Error::new(
            ErrorKind::Config,
            "canopen: PDO number must be 1..4",
        ));
    }
    node_id(node)?;
    let n = pdo as u16 - 1;
    let (comm, mapping, base) = if receive {
        (0x1400 + n, 0x1600 + n, 0x200)
    } else {
        (0x1800 + n, 0x1A00 + n, 0x180)
    };
    let cob = (base + 0x100 * n + node as u16) as u32;
    let mut out = [SdoRequest::Upload(addr(0, 0)); 14];
    let mut k = 0;
    // 5 writes and one per entry (8 at most): 13 of the 14 slots at most
    let mut push = |r: Result<SdoRequest>| -> Result<()> {
        let r = r?;
        let slot = out.get_mut(k).ok_or(Error::new(
            ErrorKind::Config,
            "canopen: PDO configuration over 14 writes",
        ))?;
        *slot = r;
        k += 1;
        Ok(())
    };
    push(SdoRequest::download(addr(comm, 1), cob | 0x8000_0000, 4))?;
    push(SdoRequest::download(addr(mapping, 0), 0, 1))?;
    for (i, e) in map.entries().enumerate() {
        push(SdoRequest::download(
            addr(mapping, i as u8 + 1),
            e.encode(),
            4,
        ))?;
    }
    push(SdoRequest::download(addr(mapping, 0), map.len as u32, 1))?;
    push(SdoRequest::download(addr(comm, 2), transmission as u32, 1))?;
    push(SdoRequest::download(addr(comm, 1), cob, 4))?;
    Ok((out, k))
}

/// Watches one node's heartbeat: the time of the last one and the state it
/// gave. Times are the caller's clock, in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeartbeatMonitor {
    node: u8,
    timeout: f64,
    last: Option<(f64, NmtState)>,
}

/// What a [`HeartbeatMonitor`] knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveness {
    /// No heartbeat seen yet.
    Unknown,
    /// Heard within the timeout, in this state.
    Alive(NmtState),
    /// Silent for longer than the timeout.
    Lost,
}

impl HeartbeatMonitor {
    /// For `node`, calling it lost after `timeout` s without a heartbeat.
    pub fn new(node: u8, timeout: f64) -> Result<Self> {
        if !(timeout.is_finite() && timeout > 0.0) {
            return Err(Error::new(
                ErrorKind::Config,
                "canopen: heartbeat timeout must be positive",
            ));
        }
        Ok(Self {
            node: node_id(node)?,
            timeout,
            last: None,
        })
    }

    /// Feed a received frame at time `now`; the state if it was this node's
    /// heartbeat.
    pub fn on_frame(&mut self, f: &Frame, now: f64) -> Option<NmtState> {
        match parse_heartbeat(f) {
            Ok((node, state)) if node == self.node => {
                self.last = Some((now, state));
                Some(state)
            }
            _ => None,
        }
    }

    /// What is known at time `now`.
    pub fn check(&self, now: f64) -> Liveness {
        match self.last {
            None => Liveness::Unknown,
            Some((t, _)) if now - t > self.timeout => Liveness::Lost,
            Some((_, s)) => Liveness::Alive(s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bytes(f: &Frame) -> (u16, &[u8]) {
        (f.standard_id().unwrap(), f.data())
    }

    #[test]
    fn nmt_heartbeat_sync_emcy_frames() {
        let f = nmt(NmtCommand::Start, 5);
        assert_eq!(bytes(&f), (0x000, &[0x01, 0x05][..]));
        assert_eq!(parse_nmt(&f).unwrap(), (NmtCommand::Start, 5));
        let h = heartbeat(5, NmtState::Operational);
        assert_eq!(bytes(&h), (0x705, &[0x05][..]));
        assert_eq!(parse_heartbeat(&h).unwrap(), (5, NmtState::Operational));
        let toggled = Frame::new(0x705, &[0x85]).unwrap();
        assert_eq!(parse_heartbeat(&toggled).unwrap().1, NmtState::Operational);
        assert_eq!(
            parse_heartbeat(&Frame::new(0x705, &[0x33]).unwrap())
                .unwrap_err()
                .kind(),
            ErrorKind::Malformed
        );
        assert_eq!(
            parse_heartbeat(&Frame::new(0x705, &[]).unwrap())
                .unwrap_err()
                .kind(),
            ErrorKind::Length
        );
        assert_eq!(bytes(&sync()), (0x080, &[][..]));
        let e = Emergency {
            node: 5,
            code: 0x2310,
            register: 0x03,
        };
        assert_eq!(
            bytes(&e.encode()),
            (0x085, &[0x10, 0x23, 0x03, 0, 0, 0, 0, 0][..])
        );
        assert_eq!(Emergency::decode(&e.encode()).unwrap(), e);
        assert!(node_id(0).is_err() && node_id(128).is_err());
    }

    #[test]
    fn sdo_frames_as_in_cia301() {
        // upload 0x6041:00 from node 5: 605 40 41 60 00 00 00 00 00
        let f = SdoRequest::Upload(addr(0x6041, 0)).encode(5);
        assert_eq!(bytes(&f), (0x605, &[0x40, 0x41, 0x60, 0, 0, 0, 0, 0][..]));
        // download u8 8 to 0x6060:00: 2F 60 60 00 08 00 00 00
        let f = SdoRequest::download(addr(0x6060, 0), 8, 1)
            .unwrap()
            .encode(5);
        assert_eq!(bytes(&f), (0x605, &[0x2F, 0x60, 0x60, 0, 8, 0, 0, 0][..]));
        let f = SdoRequest::download(addr(0x6040, 0), 0x0F, 2)
            .unwrap()
            .encode(5);
        assert_eq!(f.data()[0], 0x2B);
        let f = SdoRequest::download(addr(0x607A, 0), 0xDEAD_BEEF, 4)
            .unwrap()
            .encode(5);
        assert_eq!(f.data(), &[0x23, 0x7A, 0x60, 0, 0xEF, 0xBE, 0xAD, 0xDE]);
        assert_eq!(
            SdoRequest::decode(&f, 5).unwrap(),
            SdoRequest::Download {
                at: addr(0x607A, 0),
                len: 4,
                data: 0xDEAD_BEEFu32.to_le_bytes()
            }
        );
        // responses
        let r = SdoResponse::Uploaded {
            at: addr(0x6041, 0),
            len: 2,
            data: [0x37, 0x02, 0, 0],
        }
        .encode(5);
        assert_eq!(
            bytes(&r),
            (0x585, &[0x4B, 0x41, 0x60, 0, 0x37, 0x02, 0, 0][..])
        );
        let a = SdoResponse::Abort {
            at: addr(0x2000, 1),
            code: ABORT_NO_OBJECT,
        }
        .encode(5);
        assert_eq!(a.data(), &[0x80, 0x00, 0x20, 0x01, 0x00, 0x00, 0x02, 0x06]);
        assert_eq!(
            SdoResponse::Downloaded(addr(1, 2)).encode(5).data()[0],
            0x60
        );
    }

    #[test]
    fn sdo_client_matches_responses() {
        let mut c = SdoClient::new(5).unwrap();
        c.request(SdoRequest::Upload(addr(0x6041, 0)));
        assert!(c.on_frame(&heartbeat(5, NmtState::Operational)).is_none());
        let other = SdoResponse::Uploaded {
            at: addr(0x6064, 0),
            len: 4,
            data: [1, 0, 0, 0],
        }
        .encode(5);
        assert_eq!(
            c.on_frame(&other).unwrap().unwrap_err().kind(),
            ErrorKind::UnexpectedReply
        );
        c.request(SdoRequest::Upload(addr(0x6041, 0)));
        let ok = SdoResponse::Uploaded {
            at: addr(0x6041, 0),
            len: 2,
            data: [0x37, 0x02, 0, 0],
        }
        .encode(5);
        assert_eq!(c.on_frame(&ok).unwrap().unwrap(), 0x0237);
        assert!(!c.is_pending());
        c.request(SdoRequest::download(addr(0x2000, 1), 1, 1).unwrap());
        let abort = SdoResponse::Abort {
            at: addr(0x2000, 1),
            code: ABORT_NO_OBJECT,
        }
        .encode(5);
        let e = c.on_frame(&abort).unwrap().unwrap_err();
        assert_eq!(
            (e.kind(), e.code()),
            (ErrorKind::Device, Some(ABORT_NO_OBJECT))
        );
        // a short frame
        c.request(SdoRequest::Upload(addr(0x6041, 0)));
        let short = Frame::new(0x585, &[0x4B, 0x41, 0x60]).unwrap();
        assert_eq!(
            c.on_frame(&short).unwrap().unwrap_err().kind(),
            ErrorKind::Length
        );
        // segmented upload is not expedited
        let seg = Frame::new(0x585, &[0x41, 0x08, 0x10, 0, 20, 0, 0, 0]).unwrap();
        assert_eq!(
            SdoResponse::decode(&seg, 5).unwrap_err().kind(),
            ErrorKind::Unsupported
        );
    }

    #[test]
    fn pdo_mapping_pack_unpack_and_config() {
        let m = PdoMap::new(&[
            Mapped {
                at: addr(0x6040, 0),
                bits: 16,
            },
            Mapped {
                at: addr(0x607A, 0),
                bits: 32,
            },
        ])
        .unwrap();
        assert_eq!(
            Mapped {
                at: addr(0x607A, 0),
                bits: 32
            }
            .encode(),
            0x607A_0020
        );
        let f = m.pack(0x205, &[0x000F, (-1000i32) as u32]).unwrap();
        assert_eq!(f.data(), &[0x0F, 0x00, 0x18, 0xFC, 0xFF, 0xFF]);
        let mut v = [0u32; 2];
        m.unpack(&f, &mut v).unwrap();
        assert_eq!((v[0], v[1] as i32), (0x0F, -1000));
        assert_eq!(
            m.unpack(&Frame::new(0x205, &[0; 5]).unwrap(), &mut v)
                .unwrap_err()
                .kind(),
            ErrorKind::Length
        );
        assert!(PdoMap::new(
            &[Mapped {
                at: addr(1, 0),
                bits: 32
            }; 3]
        )
        .is_err());
        assert!(Mapped::decode(0x6040_0011).is_err());

        let (reqs, n) = pdo_config(5, 1, true, &m, 1).unwrap();
        assert_eq!(n, 7);
        let f0 = reqs[0].encode(5);
        assert_eq!(f0.data(), &[0x23, 0x00, 0x14, 0x01, 0x05, 0x02, 0x00, 0x80]);
        assert_eq!(
            reqs[2].encode(5).data(),
            &[0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60]
        );
        assert_eq!(
            reqs[6].encode(5).data(),
            &[0x23, 0x00, 0x14, 0x01, 0x05, 0x02, 0x00, 0x00]
        );
        let (treqs, _) = pdo_config(5, 1, false, &m, 1).unwrap();
        assert_eq!(treqs[0].encode(5).data()[1..5], [0x00, 0x18, 0x01, 0x85]);
    }

    #[test]
    fn heartbeat_monitor_times_out() {
        let mut m = HeartbeatMonitor::new(5, 0.1).unwrap();
        assert_eq!(m.check(0.0), Liveness::Unknown);
        assert!(m
            .on_frame(&heartbeat(6, NmtState::Operational), 0.0)
            .is_none());
        assert_eq!(
            m.on_frame(&heartbeat(5, NmtState::PreOperational), 0.0),
            Some(NmtState::PreOperational)
        );
        assert_eq!(m.check(0.05), Liveness::Alive(NmtState::PreOperational));
        assert_eq!(m.check(0.2), Liveness::Lost);
        assert!(HeartbeatMonitor::new(5, 0.0).is_err());
    }
}
