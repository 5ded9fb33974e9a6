//! The edges: readers and writers of the file formats (docs/FORMATS.md), in the units the
//! files carry, converted to and from SI at the boundary.

pub mod calibration;
pub mod column;
pub mod compare_plot;
pub mod error_model;
pub mod export;
pub mod json;
pub mod las;
pub mod limits;
pub mod log_reader;
pub mod log_writer;
pub mod meta;
pub mod number;
pub mod output;
pub mod plot;
pub mod positions;
pub mod sensor_file;
pub mod stations_file;
pub mod text;
pub mod witsml;
