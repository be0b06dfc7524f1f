//! CiA 402 (IEC 61800-7-201) drive profile: the power state machine read
//! from the statusword and driven by the controlword, for cyclic
//! synchronous position (CSP) mode.
//!
//! A host ([`Master`]) reads the state from each statusword and answers
//! with the controlword that moves the drive one transition nearer to
//! "operation enabled" (fault reset as a rising edge of bit 7, shutdown,
//! switch on, enable operation). A drive ([`Drive`]) applies a controlword
//! to its state as the profile's transition table says.
//!
//! Source: CiA 402-2 / IEC 61800-7-201 figure "state machine" and tables of
//! controlword commands and statusword bits (the same as PROTOCOLS.md).

use super::canopen::{addr, Address};

/// Controlword (0x6040).
pub const CONTROLWORD: Address = addr(0x6040, 0);
/// Statusword (0x6041).
pub const STATUSWORD: Address = addr(0x6041, 0);
/// Modes of operation (0x6060).
pub const MODES_OF_OPERATION: Address = addr(0x6060, 0);
/// Modes of operation display (0x6061).
pub const MODES_DISPLAY: Address = addr(0x6061, 0);
/// Position actual value (0x6064), increments.
pub const POSITION_ACTUAL: Address = addr(0x6064, 0);
/// Target position (0x607A), increments.
pub const TARGET_POSITION: Address = addr(0x607A, 0);
/// Interpolation time period value (0x60C2:01), in units of 10^index s.
pub const INTERPOLATION_PERIOD: Address = addr(0x60C2, 1);
/// Interpolation time index (0x60C2:02).
pub const INTERPOLATION_INDEX: Address = addr(0x60C2, 2);
/// Cyclic synchronous position mode.
pub const MODE_CSP: i8 = 8;

/// Controlword: shutdown.
pub const CW_SHUTDOWN: u16 = 0x0006;
/// Controlword: switch on.
pub const CW_SWITCH_ON: u16 = 0x0007;
/// Controlword: enable operation.
pub const CW_ENABLE_OPERATION: u16 = 0x000F;
/// Controlword: disable voltage.
pub const CW_DISABLE_VOLTAGE: u16 = 0x0000;
/// Controlword: quick stop.
pub const CW_QUICK_STOP: u16 = 0x0002;
/// Controlword: fault reset (on the rising edge of this bit).
pub const CW_FAULT_RESET: u16 = 0x0080;

/// The drive's power state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Initialising.
    NotReadyToSwitchOn,
    /// Power stage off, switch-on inhibited.
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on, not enabled.
    SwitchedOn,
    /// Enabled: it follows the target.
    OperationEnabled,
    /// Quick stop active.
    QuickStopActive,
    /// Reacting to a fault.
    FaultReactionActive,
    /// Fault.
    Fault,
}

impl State {
    /// The state a statusword reports; `None` for a bit pattern the profile
    /// does not define.
    pub fn from_statusword(sw: u16) -> Option<Self> {
        Some(match (sw & 0x4F, sw & 0x6F) {
            (0x00, _) => State::NotReadyToSwitchOn,
            (0x40, _) => State::SwitchOnDisabled,
            (0x08, _) => State::Fault,
            (0x0F, _) => State::FaultReactionActive,
            (_, 0x21) => State::ReadyToSwitchOn,
            (_, 0x23) => State::SwitchedOn,
            (_, 0x27) => State::OperationEnabled,
            (_, 0x07) => State::QuickStopActive,
            _ => return None,
        })
    }

    /// The statusword bits of the state (bits 0-3, 5, 6).
    pub fn statusword_bits(self) -> u16 {
        match self {
            State::NotReadyToSwitchOn => 0x00,
            State::SwitchOnDisabled => 0x40,
            State::ReadyToSwitchOn => 0x21,
            State::SwitchedOn => 0x23,
            State::OperationEnabled => 0x27,
            State::QuickStopActive => 0x07,
            State::FaultReactionActive => 0x0F,
            State::Fault => 0x08,
        }
    }
}

/// The host's side: the controlword that brings the drive to operation
/// enabled, one transition a cycle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Master {
    last: u16,
    /// Reset a fault when one is reported (otherwise stay in fault).
    pub reset_faults: bool,
}

impl Master {
    /// Resetting no faults.
    pub const fn new() -> Self {
        Self {
            last: 0,
            reset_faults: false,
        }
    }

    /// The next controlword for a drive reporting `statusword`, aiming at
    /// operation enabled (`enable`) or at switched off (`!enable`).
    pub fn controlword(&mut self, statusword: u16, enable: bool) -> u16 {
        let cw = match (State::from_statusword(statusword), enable) {
            (Some(State::Fault), _) if self.reset_faults => {
                // a rising edge of bit 7: low first if it was high
                if self.last & CW_FAULT_RESET != 0 {
                    CW_DISABLE_VOLTAGE
                } else {
                    CW_FAULT_RESET
                }
            }
            (Some(State::Fault | State::FaultReactionActive) | None, _) => CW_DISABLE_VOLTAGE,
            (Some(_), false) => CW_DISABLE_VOLTAGE,
            (Some(State::NotReadyToSwitchOn), true) => CW_DISABLE_VOLTAGE,
            (Some(State::SwitchOnDisabled), true) => CW_SHUTDOWN,
            (Some(State::ReadyToSwitchOn), true) => CW_SWITCH_ON,
            (Some(State::SwitchedOn | State::OperationEnabled), true) => CW_ENABLE_OPERATION,
            (Some(State::QuickStopActive), true) => CW_DISABLE_VOLTAGE,
        };
        self.last = cw;
        cw
    }
}

/// The drive's side: its state, moved by controlwords and faults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Drive {
    state: State,
    last_cw: u16,
}

impl Default for Drive {
    fn default() -> Self {
        Self::new()
    }
}

impl Drive {
    /// Switch-on disabled (after its own initialisation).
    pub const fn new() -> Self {
        Self {
            state: State::SwitchOnDisabled,
            last_cw: 0,
        }
    }

    /// The state.
    pub fn state(&self) -> State {
        self.state
    }

    /// The statusword: the state's bits, with voltage enabled (bit 4) and
    /// remote (bit 9) set.
    pub fn statusword(&self) -> u16 {
        self.state.statusword_bits() | 0x0010 | 0x0200
    }

    /// Apply a controlword (transitions 2 to 12 and 15 of the profile).
    pub fn apply(&mut self, cw: u16) -> State {
        let rising_reset = cw & CW_FAULT_RESET != 0 && self.last_cw & CW_FAULT_RESET == 0;
        self.last_cw = cw;
        let enable_voltage = cw & 0x02 != 0;
        let quick_stop_off = cw & 0x04 != 0; // quick stop is active low
        let shutdown = cw & 0x8F == CW_SHUTDOWN;
        let switch_on = cw & 0x8F == CW_SWITCH_ON;
        let enable = cw & 0x8F == CW_ENABLE_OPERATION;
        use State::*;
        self.state = match self.state {
            Fault if rising_reset => SwitchOnDisabled, // 15
            Fault | FaultReactionActive | NotReadyToSwitchOn => self.state,
            _ if !enable_voltage => SwitchOnDisabled, // 7, 9, 10, 12
            QuickStopActive => QuickStopActive,       // 16 is not offered
            _ if !quick_stop_off => match self.state {
                OperationEnabled => QuickStopActive, // 11
                _ => SwitchOnDisabled,               // 7, 10
            },
            SwitchOnDisabled if shutdown => ReadyToSwitchOn, // 2
            ReadyToSwitchOn if switch_on => SwitchedOn,      // 3
            ReadyToSwitchOn if enable => OperationEnabled,   // 3 + 4
            SwitchedOn if enable => OperationEnabled,        // 4
            SwitchedOn if shutdown => ReadyToSwitchOn,       // 6
            OperationEnabled if switch_on => SwitchedOn,     // 5
            OperationEnabled if shutdown => ReadyToSwitchOn, // 8
            s => s,
        };
        self.state
    }

    /// A fault occurred (transitions 13 and 14 at once).
    pub fn fault(&mut self) {
        self.state = State::Fault;
    }

    /// The drive follows its target position.
    pub fn is_enabled(&self) -> bool {
        self.state == State::OperationEnabled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statusword_decoding_with_extra_bits() {
        assert_eq!(
            State::from_statusword(0x0250),
            Some(State::SwitchOnDisabled)
        );
        assert_eq!(State::from_statusword(0x0231), Some(State::ReadyToSwitchOn));
        assert_eq!(State::from_statusword(0x0233), Some(State::SwitchedOn));
        assert_eq!(
            State::from_statusword(0x1237),
            Some(State::OperationEnabled)
        );
        assert_eq!(State::from_statusword(0x0218), Some(State::Fault));
        assert_eq!(State::from_statusword(0x0017), Some(State::QuickStopActive));
        assert_eq!(State::from_statusword(0x0001), None);
        for s in [
            State::NotReadyToSwitchOn,
            State::SwitchOnDisabled,
            State::ReadyToSwitchOn,
            State::SwitchedOn,
            State::OperationEnabled,
            State::QuickStopActive,
            State::FaultReactionActive,
            State::Fault,
        ] {
            assert_eq!(
                State::from_statusword(s.statusword_bits() | 0x0210),
                Some(s)
            );
        }
    }

    #[test]
    fn master_brings_a_drive_to_operation_enabled() {
        let mut m = Master::new();
        let mut d = Drive::new();
        let mut words = [0u16; 3];
        for w in &mut words {
            *w = m.controlword(d.statusword(), true);
            d.apply(*w);
        }
        assert_eq!(words, [CW_SHUTDOWN, CW_SWITCH_ON, CW_ENABLE_OPERATION]);
        assert!(d.is_enabled());
        assert_eq!(m.controlword(d.statusword(), true), CW_ENABLE_OPERATION);
        d.apply(m.controlword(d.statusword(), false));
        assert_eq!(d.state(), State::SwitchOnDisabled);
    }

    #[test]
    fn faults_stay_unless_reset_by_a_rising_edge() {
        let mut m = Master::new();
        let mut d = Drive::new();
        for _ in 0..3 {
            d.apply(m.controlword(d.statusword(), true));
        }
        d.fault();
        for _ in 0..4 {
            d.apply(m.controlword(d.statusword(), true));
        }
        assert_eq!(d.state(), State::Fault, "no reset unless asked");
        m.reset_faults = true;
        d.apply(CW_FAULT_RESET);
        assert_eq!(d.state(), State::SwitchOnDisabled);
        d.fault();
        // holding 0x80 is not an edge
        d.apply(CW_FAULT_RESET);
        assert_eq!(d.state(), State::Fault);
        for _ in 0..6 {
            d.apply(m.controlword(d.statusword(), true));
        }
        assert!(d.is_enabled());
    }

    #[test]
    fn quick_stop_and_shutdown_paths() {
        let mut d = Drive::new();
        for cw in [CW_SHUTDOWN, CW_SWITCH_ON, CW_ENABLE_OPERATION] {
            d.apply(cw);
        }
        assert_eq!(d.apply(CW_QUICK_STOP), State::QuickStopActive);
        assert_eq!(d.apply(CW_ENABLE_OPERATION), State::QuickStopActive);
        assert_eq!(d.apply(CW_DISABLE_VOLTAGE), State::SwitchOnDisabled);
        assert_eq!(
            d.apply(CW_SWITCH_ON),
            State::SwitchOnDisabled,
            "no skipping transition 2"
        );
        d.apply(CW_SHUTDOWN);
        assert_eq!(d.apply(CW_ENABLE_OPERATION), State::OperationEnabled);
        assert_eq!(d.apply(CW_SHUTDOWN), State::ReadyToSwitchOn);
    }
}
