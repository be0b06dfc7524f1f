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
#[allow(unused_imports)]
use std::vec;

pub mod cia402;
pub mod ft300;
pub mod netft;
pub mod ur;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use forcectl_core::ft::{FtCalibration, ToolGravity};
use forcectl_core::plant::Wrench;
use nalgebra::{Matrix3, Vector3};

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

/// The wrench a simulated sensor measures, `[Fx, Fy, Fz, Tx, Ty, Tz]` in N
/// and N·m, and the sensor's orientation in the base frame (identity
/// unless set), shared with whoever drives the simulation; each setting
/// has a version (a lock-step sensor reports each version once, numbered).
/// What the sensor reports of them is its [`Mount`]'s business.
#[derive(Debug, Clone, Default)]
pub struct WrenchCell(Arc<Mutex<CellState>>);

#[derive(Debug, Clone, Copy)]
struct CellState {
    wrench: [f64; 6],
    version: u32,
    orientation: Matrix3<f64>,
}

impl Default for CellState {
    fn default() -> Self {
        Self {
            wrench: [0.0; 6],
            version: 0,
            orientation: Matrix3::identity(),
        }
    }
}

impl WrenchCell {
    /// Starting at `w`.
    pub fn new(w: [f64; 6]) -> Self {
        Self(Arc::new(Mutex::new(CellState {
            wrench: w,
            ..Default::default()
        })))
    }

    /// Set the wrench (the orientation kept); its version.
    pub fn set(&self, w: [f64; 6]) -> u32 {
        let mut c = lock(&self.0);
        c.version = c.version.wrapping_add(1);
        c.wrench = w;
        c.version
    }

    /// Set the wrench (base frame) and the sensor's orientation in the base
    /// frame `r` (a rotation matrix) at once; its version.
    pub fn set_oriented(&self, w: [f64; 6], r: Matrix3<f64>) -> u32 {
        let mut c = lock(&self.0);
        c.version = c.version.wrapping_add(1);
        c.wrench = w;
        c.orientation = r;
        c.version
    }

    /// The wrench.
    pub fn get(&self) -> [f64; 6] {
        lock(&self.0).wrench
    }

    /// The wrench and its version.
    pub fn versioned(&self) -> ([f64; 6], u32) {
        let c = lock(&self.0);
        (c.wrench, c.version)
    }

    /// The wrench, the orientation and their version.
    pub fn oriented(&self) -> ([f64; 6], Matrix3<f64>, u32) {
        let c = lock(&self.0);
        (c.wrench, c.orientation, c.version)
    }

    /// What a sensor on `mount` reports now, and its version.
    pub fn reading(&self, mount: &Mount) -> ([f64; 6], u32) {
        let (w, r, v) = self.oriented();
        (mount.reading(&w, &r), v)
    }
}

/// How a simulated force/torque sensor is mounted and what hangs on it:
/// it reports the measured wrench (a [`WrenchCell`]'s, base frame) in its
/// own frame, turned by its orientation `R` (`Rᵀ·F`, `Rᵀ·T`), or in the
/// base frame with `base_frame`, plus the weight of its `tool` (core's
/// [`ToolGravity::load`] under `gravity`): what a real sensor on a robot's
/// flange reads; with a `calibration`, as the gauge values it came from. The default (no tool, sensor frame) with the cell's
/// default orientation (identity) reports the cell's wrench unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// The tool hanging on the sensor (mass, kg; centre of mass in the
    /// sensor frame, m).
    pub tool: Option<ToolGravity<f64>>,
    /// Gravity in the base frame, m/s².
    pub gravity: Vector3<f64>,
    /// Report in the base frame (as a UR's TCP wrench) instead of the
    /// sensor's.
    pub base_frame: bool,
    /// Report gauge values, `M⁻¹·(f − c)` of this calibration, instead of
    /// the wrench `f` (a sensor without its calibration applied).
    pub calibration: Option<FtCalibration<f64>>,
}

impl Default for Mount {
    fn default() -> Self {
        Self {
            tool: None,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            base_frame: false,
            calibration: None,
        }
    }
}

impl Mount {
    /// What the sensor reports when it measures `w` (base frame) at
    /// orientation `r`.
    pub fn reading(&self, w: &[f64; 6], r: &Matrix3<f64>) -> [f64; 6] {
        let f = Vector3::new(w[0], w[1], w[2]);
        let t = Vector3::new(w[3], w[4], w[5]);
        let (mut f, mut t) = (r.transpose() * f, r.transpose() * t);
        if let Some(tool) = &self.tool {
            let l = tool.load(r, &self.gravity);
            f += l.force;
            t += l.torque;
        }
        if self.base_frame {
            (f, t) = (r * f, r * t);
        }
        let w = [f.x, f.y, f.z, t.x, t.y, t.z];
        match &self.calibration {
            Some(c) => {
                let v = c.voltages(&Wrench::from_array(w));
                [v[0], v[1], v[2], v[3], v[4], v[5]]
            }
            None => w,
        }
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

/// A robot simulator coupled to a simulation that someone else steps (a
/// rehearsal): the device reports the joint state its owner publishes and
/// hands over each set-point it decodes, so the protocol carries the whole
/// loop while the physics stays the owner's, in lock step: the device
/// reports each published state once, and the owner waits for the
/// set-points of a period before it steps.
#[derive(Debug, Clone)]
pub struct Coupling(Arc<(Mutex<CouplingState>, std::sync::Condvar)>);

/// What a [`Coupling`] holds.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingState {
    /// The simulation's time, s.
    pub time: f64,
    /// Joint positions, rad (or m).
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// How many states were published.
    pub published: u64,
    /// The last set-point decoded, per joint.
    pub targets: Vec<f64>,
    /// Set-points decoded, per joint.
    pub received: Vec<u64>,
    /// Set-points are taken (after the drives' set-up).
    pub stepping: bool,
}

impl Coupling {
    /// `q0.len()` joints at rest at `q0`, not stepping yet.
    pub fn new(q0: &[f64]) -> Self {
        let n = q0.len();
        Self(Arc::new((
            Mutex::new(CouplingState {
                time: 0.0,
                q: q0.to_vec(),
                qd: vec![0.0; n],
                published: 0,
                targets: q0.to_vec(),
                received: vec![0; n],
                stepping: false,
            }),
            std::sync::Condvar::new(),
        )))
    }

    /// A copy of the state.
    pub fn get(&self) -> CouplingState {
        lock(&self.0 .0).clone()
    }

    /// Take set-points from now on (or not).
    pub fn set_stepping(&self, on: bool) {
        lock(&self.0 .0).stepping = on;
        self.0 .1.notify_all();
    }

    /// The owner: the joint state at `time`.
    pub fn publish(&self, time: f64, q: &[f64], qd: &[f64]) {
        let mut s = lock(&self.0 .0);
        s.time = time;
        s.q.copy_from_slice(q);
        s.qd.copy_from_slice(qd);
        s.published += 1;
        drop(s);
        self.0 .1.notify_all();
    }

    /// The owner: wait until every joint has had `count` set-points (at
    /// most `timeout`); the set-points, or `None` on a timeout.
    pub fn wait_targets(&self, count: u64, timeout: Duration) -> Option<Vec<f64>> {
        let deadline = Instant::now() + timeout;
        let mut s = lock(&self.0 .0);
        loop {
            if s.received.iter().all(|&r| r >= count) {
                return Some(s.targets.clone());
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            s = self
                .0
                 .1
                .wait_timeout(s, left)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }

    /// The device: set-points decoded for joints `first..`; the number of
    /// states published before them (`None` while not stepping: they are
    /// ignored).
    pub(crate) fn receive(&self, first: usize, targets: &[f64]) -> Option<u64> {
        let mut s = lock(&self.0 .0);
        if !s.stepping {
            return None;
        }
        let published = s.published;
        for (j, &x) in targets.iter().enumerate() {
            let j = first + j;
            if j < s.targets.len() {
                s.targets[j] = x;
                s.received[j] += 1;
            }
        }
        drop(s);
        self.0 .1.notify_all();
        Some(published)
    }

    /// The device: wait until more than `published` states were published
    /// (at most `timeout`, or until `shared` stops); the state.
    pub(crate) fn wait_published(
        &self,
        published: u64,
        timeout: Duration,
        shared: &Shared,
    ) -> Option<CouplingState> {
        let deadline = Instant::now() + timeout;
        let mut s = lock(&self.0 .0);
        loop {
            if s.published > published {
                return Some(s.clone());
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || shared.stopped() {
                return None;
            }
            s = self
                .0
                 .1
                .wait_timeout(s, left.min(Duration::from_millis(20)))
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
    }
}
