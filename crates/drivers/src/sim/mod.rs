//! Device simulators that speak the real protocols, on a loopback port or
//! a pty, so a driver (forcectl's or anyone's) can be run against them:
//! a virtual Net F/T ([`netft`]), FT 300 ([`ft300`]), CiA 402 drive over
//! slcan ([`cia402`]) and UR controller ([`ur`]). The robots move by
//! forcectl-sim's position servo; the sensors report the wrench in a
//! [`WrenchCell`] their owner sets (a constant for `forcectl sim-device`).
//!
//! Each runs on its own thread until its handle is dropped, and takes
//! faults ([`Fault`]) to rehearse what a real device does wrong.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;

pub mod cia402;
pub mod ft300;
pub mod netft;
pub mod ur;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A fault to inject into a simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Stop sending anything (a cable pulled, a device hung).
    Silent,
    /// Corrupt what is sent (a wrong checksum or length).
    Corrupt,
    /// Report a device fault (Net F/T status, drive fault with EMCY).
    DeviceFault,
    /// Close the connection (TCP devices).
    Close,
}

/// The wrench a simulated sensor reports, `[Fx, Fy, Fz, Tx, Ty, Tz]` in N
/// and N·m, shared with whoever drives the simulation.
#[derive(Debug, Clone, Default)]
pub struct WrenchCell(Arc<Mutex<[f64; 6]>>);

impl WrenchCell {
    /// Starting at `w`.
    pub fn new(w: [f64; 6]) -> Self {
        Self(Arc::new(Mutex::new(w)))
    }

    /// Set the wrench.
    pub fn set(&self, w: [f64; 6]) {
        *lock(&self.0) = w;
    }

    /// The wrench.
    pub fn get(&self) -> [f64; 6] {
        *lock(&self.0)
    }
}

/// Lock, ignoring poisoning (a simulator thread that panicked leaves plain
/// data behind).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// What a simulator shares with its handle.
#[derive(Debug, Default)]
pub(crate) struct Shared {
    pub stop: AtomicBool,
    pub fault: Mutex<Option<Fault>>,
}

impl Shared {
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    pub fn fault(&self) -> Option<Fault> {
        *lock(&self.fault)
    }
}

/// A running simulator: stops when dropped.
#[derive(Debug)]
pub struct Handle {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    /// Where a client connects: `127.0.0.1:PORT` or a pty path.
    pub address: String,
}

impl Handle {
    pub(crate) fn new(shared: Arc<Shared>, thread: JoinHandle<()>, address: String) -> Self {
        Self {
            shared,
            thread: Some(thread),
            address,
        }
    }

    /// Inject `fault` (or clear it with `None`).
    pub fn inject(&self, fault: Option<Fault>) {
        *lock(&self.shared.fault) = fault;
    }

    /// The simulator thread is still running.
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Stop and wait for the thread.
    pub fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Ticks at a fixed period against absolute deadlines.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ticker {
    next: Instant,
    period: Duration,
}

impl Ticker {
    pub fn new(period: Duration) -> Self {
        Self {
            next: Instant::now() + period,
            period,
        }
    }

    /// Time until the next tick.
    pub fn until(&self) -> Duration {
        self.next.saturating_duration_since(Instant::now())
    }

    /// The tick is due within 20 µs (not worth a sleep).
    pub fn due_soon(&self) -> bool {
        self.until() <= Duration::from_micros(20)
    }

    /// The tick is due: advance to the next one (skipping missed ones).
    pub fn due(&mut self) -> bool {
        let now = Instant::now();
        if now < self.next {
            return false;
        }
        self.next += self.period;
        if self.next < now {
            self.next = now + self.period;
        }
        true
    }
}
