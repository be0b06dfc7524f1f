//! The drivers against the simulators, over real sockets and ptys: each
//! device's handshake, data, and the faults a driver must report.

mod devices;
mod peers;
mod robust;
