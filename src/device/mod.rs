//! The probe link (docs/PROTOCOL.md): the framed serial protocol, the host side
//! that drives a probe over it, and a probe emulator that speaks it on a pseudo-terminal.
//!
//! - [`cobs`], [`frame`]: byte stuffing, CRC-16/CCITT-FALSE, sequence numbers; the
//!   streaming decoder that resynchronises at the next delimiter and counts what it drops.
//! - [`message`]: every message, fixed little-endian layouts.
//! - [`error`]: what can go wrong ([`Error`]): the link, an acquisition that stopped, the log.
//!
//! This is an edge of the crate (it does I/O on serial ports); the physics it needs comes
//! from [`crate::core`].

pub mod cobs;
pub mod emulator;
pub mod error;
pub mod frame;
pub mod host;
pub mod line;
pub mod link;
pub mod log;
pub mod message;

pub use error::{Error, Result};
