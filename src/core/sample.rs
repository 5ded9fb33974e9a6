//! The data that flows between the readers, the station finder and the solvers.

use crate::core::qc::flag::Flag;
use nalgebra::Vector3;

/// One probe sample, calibrated or raw, in SI units.
///
/// Axes are the rotating frame's (F): x the gyro's sensitive axis, z up-hole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Probe time, s, strictly increasing within a log.
    pub t_s: f64,
    /// Cable depth (measured depth), m, if the log has it.
    pub depth_m: Option<f64>,
    /// Frame-angle sensor: the frame's angle relative to the housing, rad. Positive in
    /// the sense of the toolface psi: turning the frame by +90 deg makes the old y axis
    /// the new x axis.
    pub frame_rad: Option<f64>,
    /// The one gyro's rate along the frame's x axis, rad/s.
    pub gyro_rps: f64,
    /// The accelerometers' specific force along the frame's x, y, z, m/s^2 (at rest
    /// `g (s theta s psi, s theta c psi, c theta)`).
    pub accel_mps2: Vector3<f64>,
    /// Sensor temperature, deg C, if logged.
    pub temp_c: Option<f64>,
}

/// The average of one frame position of a point station (a row of the position
/// summary, docs/FORMATS.md section 2).
#[derive(Debug, Clone, PartialEq)]
pub struct PositionMean {
    /// 1..=5 in the order visited (nominally 0, 90, 180, 270, 0 deg of frame angle).
    pub position: u8,
    /// Mid-time of the averaging window, s.
    pub t_s: f64,
    /// Mean frame angle relative to the housing, rad, if the log has a frame sensor.
    pub frame_rad: Option<f64>,
    /// Mean gyro rate, rad/s.
    pub gyro_rps: f64,
    /// Mean specific force in F, m/s^2.
    pub accel_mps2: Vector3<f64>,
    /// Number of samples averaged (None where a summary file does not say): the samples
    /// kept, outliers not counted.
    pub samples: Option<usize>,
    /// Length of the averaging window, s (None where a summary file does not say).
    pub duration_s: Option<f64>,
    /// Samples of the window left out of the mean as outliers (the station finder's
    /// robust averaging, `core::stations`); None where a summary file does not say.
    pub rejected: Option<usize>,
}

impl PositionMean {
    /// Whether the position left out more than [`OUTLIER_FRACTION`] of its samples as
    /// outliers (unknown counts: no).
    pub fn many_outliers(&self) -> bool {
        match (self.samples, self.rejected) {
            (Some(kept), Some(r)) => r as f64 > OUTLIER_FRACTION * (kept + r) as f64,
            _ => false,
        }
    }
}

/// A position that leaves out more than this fraction of its samples as outliers makes
/// its station fail QC (`outliers`): on Gaussian noise the robust averaging leaves out
/// about one sample in 1e8, so a position with more was disturbed (the probe knocked, a
/// noisy sensor) beyond what its error model describes.
pub const OUTLIER_FRACTION: f64 = 0.01;

/// What is wrong with a station as found in the data (reported, never guessed around).
#[derive(Debug, Clone, PartialEq)]
pub enum StationProblem {
    /// Frame position `position` (1..=5) never came to rest at its angle.
    MissingPosition { position: u8 },
    /// Frame position `position` rested for less than the averaging time asked for.
    ShortPosition {
        position: u8,
        duration_s: f64,
        wanted_s: f64,
    },
    /// Frame position `position` left out more than [`OUTLIER_FRACTION`] of its samples
    /// as outliers.
    Outliers {
        position: u8,
        rejected: usize,
        samples: usize,
    },
}

impl StationProblem {
    /// The QC flag of the problem.
    pub fn qc_flag(&self) -> Flag {
        match self {
            StationProblem::MissingPosition { .. } => Flag::MissingPosition,
            StationProblem::ShortPosition { .. } => Flag::ShortPosition,
            StationProblem::Outliers { .. } => Flag::Outliers,
        }
    }
}

impl std::fmt::Display for StationProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StationProblem::MissingPosition { position } => write!(f, "position {position} missing"),
            StationProblem::ShortPosition {
                position,
                duration_s,
                wanted_s,
            } => {
                write!(
                    f,
                    "position {position} held {duration_s:.1} s, less than {wanted_s:.1} s"
                )
            }
            StationProblem::Outliers {
                position,
                rejected,
                samples,
            } => write!(
                f,
                "position {position} left out {rejected} of {} samples as outliers",
                rejected + samples
            ),
        }
    }
}

/// A point station: its depth and the averages of the frame positions it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct StationPositions {
    /// 1-based station number in the order found.
    pub station: usize,
    /// Measured depth, m (0 where the input has no depth, e.g. a lab table).
    pub md_m: f64,
    /// The positions found, in visiting order (up to five; see `problems` when fewer).
    pub positions: Vec<PositionMean>,
    pub problems: Vec<StationProblem>,
}

impl StationPositions {
    /// The samples its positions left out as outliers, where every position says (None
    /// for a summary without the `rejected` column).
    pub fn rejected(&self) -> Option<usize> {
        self.positions.iter().map(|p| p.rejected).sum()
    }

    /// The [`StationProblem::Outliers`] of its positions.
    pub fn outlier_problems(&self) -> Vec<StationProblem> {
        self.positions
            .iter()
            .filter(|p| p.many_outliers())
            .map(|p| StationProblem::Outliers {
                position: p.position,
                rejected: p.rejected.unwrap_or(0),
                samples: p.samples.unwrap_or(0),
            })
            .collect()
    }

    /// True when all five positions are there in order.
    pub fn is_complete(&self) -> bool {
        self.positions.len() == 5
            && self
                .positions
                .iter()
                .enumerate()
                .all(|(i, p)| p.position as usize == i + 1)
    }
}
