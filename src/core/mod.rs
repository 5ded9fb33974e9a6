//! The pure core: physics and algorithms, SI units, no I/O.

pub mod allan;
pub mod budget;
pub mod compass;
pub mod continuous;
pub mod earth;
pub mod frames;
pub mod north;
pub mod probe;
pub mod qc;
pub mod sample;
pub mod sensor;
pub mod simulate;
pub mod stations;
pub mod trajectory;
