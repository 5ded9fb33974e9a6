//! gyrosurvey: the survey processor of a borehole gyro-inclinometer built around one
//! single-axis MEMS gyro and a three-axis accelerometer on a motor-turned frame.
//!
//! The crate is split in two, and the split is the architecture:
//!
//! - [`core`]: the physics. Earth model, frames, point compassing, station finding,
//!   trajectory, simulation. Pure functions over slices and values, SI units inside
//!   (radians, rad/s, m/s^2, metres, seconds). No I/O, no terminal, no command line.
//! - [`io`]: the edges. Readers and writers of the file formats of
//!   docs/FORMATS.md, in the units the files carry (`_deg`, `_dph`, `_g`),
//!   converted to SI at the boundary.
//! - [`survey`]: the survey pipeline as a library: open and sniff an input once, the one
//!   calibration rule, ingest, compass or integrate, trajectory, QC, repeatability.
//! - [`report`]: the survey report built from what the survey computed; [`device`]: the
//!   probe over a serial line.
//!
//! The command line (one file per subcommand: its arguments, its help, its `run()`) is
//! private to the binary.
//!
//! The conventions (docs/METHOD.md section 2): geographic frame ENU; sensor frame z up-hole;
//! azimuth A of the down-hole direction clockwise from north in [0, 2 pi); inclination
//! theta from the vertical in [0, pi]; frame toolface psi about z, psi = 0 puts +y on
//! the high side; the gyro's sensitive axis is the frame's x axis.

pub mod core;
pub mod device;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod io;
pub mod report;
pub mod survey;
pub mod units;
