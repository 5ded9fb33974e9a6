//! The streaming point-station finder: from a stream of samples to point stations and
//! the averages of their five frame positions (docs/FORMATS.md section 1, docs/METHOD.md section
//! 4), in bounded memory (a window of rates, and at most a position's samples for its
//! robust mean).
//!
//! # What a station is
//!
//! A point station is the probe standing still at one depth while the frame rests at
//! about 0, 90, 180, 270 and back to 0 degrees relative to the frame angle of the
//! station's first rest. Position 5 may be reached by turning back (-270) or on (+360):
//! angles are compared modulo 360.
//!
//! # How it is found
//!
//! - **Frame angle.** From the frame-angle sensor (`frame_rad`) when the sample has one;
//!   otherwise from the accelerometer toolface `psi = atan2(nx, ny)` (docs/METHOD.md section
//!   2), which turns with the frame as long as the probe is inclined by at least
//!   [`FinderOptions::min_toolface_inclination_rad`] (3 deg). Closer to the vertical the
//!   toolface is undefined: such a sample has no angle, the frame's turns cannot be seen,
//!   and no station is looked for there (the samples are counted in
//!   [`FinderStats::no_angle`]). A log of a vertical hole needs its `frame_deg` column.
//! - **Still.** Over a trailing window of [`FinderOptions::rate_window_s`] (0.5 s) the
//!   frame's angular rate and the depth rate are the slope between the means of the
//!   window's older and newer halves (noise averages down; a step shows after half a
//!   window). A sample is still when the frame turns slower than
//!   [`FinderOptions::rate_tol_rps`] (2 deg/s; a 90-degree turn takes a few seconds,
//!   so a turning frame is 10 times faster) and the depth moves slower than
//!   [`FinderOptions::depth_rate_tol_mps`] (0.02 m/s).
//! - **Rest.** A run of samples whose (half-window smoothed) angle stays within
//!   [`FinderOptions::rest_tol_rad`] (1 deg) of the run's mean. Within it, a sample is
//!   averaged only when it is still and the frame has been still for
//!   [`FinderOptions::settle_s`] (0.5 s: the motor and the probe settle after a stop).
//!   A sample is averaged only once the frame has stayed still for
//!   [`FinderOptions::guard_s`] (0.5 s) after it: the trailing window sees the start of a
//!   turn late, and this keeps its first samples out.
//!   A run counts as a rest when its averaged samples span at least
//!   [`FinderOptions::min_rest_s`] (1 s); shorter runs are turning or jitter.
//! - **Depth.** With a depth column, a station lies within
//!   [`FinderOptions::depth_tol_m`] (0.1 m) of its mean depth; leaving it ends the station.
//! - **Positions.** The first rest of a station is position 1 and fixes the reference
//!   angle; each further rest is classed by its angle from the reference, to the nearest
//!   multiple of 90 deg if within [`FinderOptions::position_tol_rad`] (10 deg; else it is
//!   not a position and is counted in [`FinderStats::unclassified_rests`]). A rest of
//!   the class of the last position, starting within [`FinderOptions::merge_gap_s`]
//!   (2 s) of its end, continues that position (the frame jittered). Otherwise it is the
//!   next position of its class in the order 0, 90, 180, 270, 0; positions skipped are
//!   missing. A rest that fits no later position starts a new station.
//! - **Problems.** A missing position, or one held (from the arrival of the frame to its
//!   departure) shorter than `tau_s * (1 - tau_slack)` (2 %), is a [`StationProblem`]:
//!   reported, never guessed around.
//! - **Not a station.** A single rest (the frame never turned: a pause on the way in, the
//!   probe waiting at the surface) is not reported as a station; it is counted in
//!   [`FinderStats::lone_rests`].
//! - **Robust means.** A sample further than [`OUTLIER_SIGMAS`] robust sigmas (1.4826
//!   times the median absolute deviation, floored at [`ROBUST_SIGMA_FLOOR`]) from its
//!   position's median on the gyro or on any accelerometer axis is an outlier: left out of
//!   the position (its means, frame angle and window) and counted
//!   ([`PositionMean::rejected`], [`FinderStats::rejected`]). More than
//!   [`crate::core::sample::OUTLIER_FRACTION`] of a position's samples left out is a
//!   [`StationProblem::Outliers`]. A position keeps at most 32 768 samples' values for
//!   this (the first of them judge the rest of a longer one), so memory stays bounded.
//!
//! Without a depth column only the frame tells stations apart: a station ends when a rest
//! fits no later position. A probe moved between stations with its frame left at 0 then
//! makes one long rest of the last position and the next station's first; give the log
//! its depth.

use crate::core::sample::{PositionMean, Sample, StationPositions, StationProblem};
use crate::units::wrap_pi;
use nalgebra::Vector3;
use std::collections::VecDeque;
use std::f64::consts::FRAC_PI_2;

/// The tolerances of the finder (module doc for their meaning). SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct FinderOptions {
    /// The averaging time asked for at each position, s: a position held shorter is a
    /// [`StationProblem::ShortPosition`]. None: not checked.
    pub tau_s: Option<f64>,
    /// A rest is a frame position when within this of a multiple of 90 deg from the
    /// station's first rest, rad (default 10 deg).
    pub position_tol_rad: f64,
    /// The frame angle stays within this of a rest's mean, rad (default 1 deg).
    pub rest_tol_rad: f64,
    /// Still: the frame turns slower than this, rad/s (default 2 deg/s).
    pub rate_tol_rps: f64,
    /// Still: the depth changes slower than this, m/s (default 0.02 m/s).
    pub depth_rate_tol_mps: f64,
    /// The trailing window the rates are measured over, s (default 0.5 s).
    pub rate_window_s: f64,
    /// Samples within this time after the frame became still are not averaged, s
    /// (default 0.5 s).
    pub settle_s: f64,
    /// Samples within this time before the frame moves again are not averaged, s
    /// (default 0.5 s).
    pub guard_s: f64,
    /// A station's depth stays within this of its mean, m (default 0.1 m).
    pub depth_tol_m: f64,
    /// A rest needs averaged samples spanning at least this, s (default 1 s).
    pub min_rest_s: f64,
    /// A rest of the same class starting within this of the last position's end
    /// continues it, s (default 2 s).
    pub merge_gap_s: f64,
    /// A position is short when held less than `tau_s * (1 - tau_slack)` (default 0.02).
    pub tau_slack: f64,
    /// A rest averages at most this span of samples, s, from its first averaged sample;
    /// the rest of it is not averaged (None: the whole rest). Continuous mode sets it to
    /// the averaging time: there a start station's last position can run on into the
    /// frame's hold before the winch starts, where the frame already sits within the rest
    /// tolerance of its holding angle, and shift the position's mid-time.
    pub max_rest_s: Option<f64>,
    /// Without a frame sensor, the accelerometer toolface gives the frame angle when
    /// the probe is inclined by at least this, rad (default 3 deg).
    pub min_toolface_inclination_rad: f64,
}

impl Default for FinderOptions {
    fn default() -> Self {
        FinderOptions {
            tau_s: None,
            position_tol_rad: 10f64.to_radians(),
            rest_tol_rad: 1f64.to_radians(),
            rate_tol_rps: 2f64.to_radians(),
            depth_rate_tol_mps: 0.02,
            rate_window_s: 0.5,
            settle_s: 0.5,
            guard_s: 0.5,
            depth_tol_m: 0.1,
            min_rest_s: 1.0,
            merge_gap_s: 2.0,
            tau_slack: 0.02,
            min_toolface_inclination_rad: 3f64.to_radians(),
            max_rest_s: None,
        }
    }
}

/// What the finder saw, for the ingest summary.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FinderStats {
    /// Samples pushed.
    pub samples: u64,
    /// Samples averaged into the positions of the stations reported (outliers not
    /// counted).
    pub averaged: u64,
    /// Samples of those positions left out of their means as outliers.
    pub rejected: u64,
    /// Samples without a frame angle (no frame sensor and the probe near the vertical).
    pub no_angle: u64,
    /// Rests not near a multiple of 90 deg from their station's first rest.
    pub unclassified_rests: u64,
    /// Rests that made no station (the frame did not turn).
    pub lone_rests: u64,
}

/// The streaming station finder. Push samples in time order; a station comes out when
/// it ends (the probe moves, or a rest begins the next one), the last from
/// [`StationFinder::finish`].
#[derive(Debug, Clone)]
pub struct StationFinder {
    opts: FinderOptions,
    window: RateWindow,
    source: Option<AngleSource>,
    /// The previous sample's angle, for unwrapping, rad.
    prev_angle: f64,
    /// The frame angle made continuous across +-pi, rad.
    unwrapped: f64,
    last_t: Option<f64>,
    /// The latest sample interval, s.
    dt: f64,
    last_depth: Option<f64>,
    depth: Option<Mean>,
    dwell: Option<Dwell>,
    /// Still samples of the dwell not yet `guard_s` old: averaged once they are.
    pending: VecDeque<Pending>,
    station: Option<StationAcc>,
    reported: usize,
    stats: FinderStats,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum AngleSource {
    FrameSensor,
    Toolface,
}

impl StationFinder {
    pub fn new(opts: FinderOptions) -> Self {
        StationFinder {
            opts,
            window: RateWindow::default(),
            source: None,
            prev_angle: 0.0,
            unwrapped: 0.0,
            last_t: None,
            dt: 0.0,
            last_depth: None,
            depth: None,
            dwell: None,
            pending: VecDeque::new(),
            station: None,
            reported: 0,
            stats: FinderStats::default(),
        }
    }

    pub fn stats(&self) -> &FinderStats {
        &self.stats
    }

    /// Takes the next sample (time strictly increasing); returns a station when this
    /// sample ended one.
    pub fn push(&mut self, s: &Sample) -> Option<StationPositions> {
        self.stats.samples += 1;
        if let Some(prev) = self.last_t {
            self.dt = s.t_s - prev;
        }
        self.last_t = Some(s.t_s);
        let depth = s.depth_m.or(self.last_depth);
        self.last_depth = depth;
        let mut out = None;

        if let Some(d) = depth {
            let moved = self
                .depth
                .as_ref()
                .map_or(true, |m| (d - m.mean()).abs() > self.opts.depth_tol_m);
            if moved {
                out = self.end_station();
                self.depth = Some(Mean::default());
            }
            if let Some(m) = self.depth.as_mut() {
                m.add(d);
            }
        }

        let Some((source, angle)) = self.angle_of(s) else {
            self.stats.no_angle += 1;
            merge(&mut out, self.close_dwell());
            self.window.clear();
            return out;
        };
        if self.source != Some(source) {
            // Angles from the sensor and from the toolface have different zeros: a change
            // of source ends the station (it happens only where a frame reading is missing).
            if self.source.is_some() {
                merge(&mut out, self.end_station());
            }
            self.source = Some(source);
            self.window.clear();
            self.unwrapped = angle;
        } else {
            self.unwrapped += wrap_near(angle - self.prev_angle);
        }
        self.prev_angle = angle;
        let u = self.unwrapped;
        self.window
            .push(s.t_s, u, depth.unwrap_or(0.0), self.opts.rate_window_s);
        let still = match self.window.rates(self.opts.rate_window_s) {
            Some((rate_u, rate_d)) => {
                rate_u.abs() < self.opts.rate_tol_rps
                    && (depth.is_none() || rate_d.abs() < self.opts.depth_rate_tol_mps)
            }
            None => false,
        };
        let smoothed = self.window.recent_mean().unwrap_or(u);

        if self
            .dwell
            .as_ref()
            .is_some_and(|d| (smoothed - d.anchor.mean()).abs() > self.opts.rest_tol_rad)
        {
            merge(&mut out, self.close_dwell());
        }
        let dwell = self.dwell.get_or_insert_with(|| Dwell::new(s.t_s));
        dwell.t_last = s.t_s;
        dwell.anchor.add(smoothed);
        if !still {
            dwell.still_since = None;
            self.pending.clear();
            return out;
        }
        let since = *dwell.still_since.get_or_insert(s.t_s);
        if s.t_s - since >= self.opts.settle_s {
            let frame = match source {
                AngleSource::FrameSensor => s.frame_rad,
                AngleSource::Toolface => None,
            };
            if self.pending.len() >= RateWindow::MAX_LEN {
                self.pending.pop_front();
            }
            self.pending.push_back(Pending {
                s: *s,
                angle: u,
                frame,
                depth,
            });
        }
        while let Some(p) = self.pending.front() {
            if s.t_s - p.s.t_s < self.opts.guard_s {
                break;
            }
            dwell.average(&p.s, p.angle, p.frame, p.depth, self.opts.max_rest_s);
            self.pending.pop_front();
        }
        out
    }

    /// Ends the stream: the station in progress, if it is one.
    pub fn finish(self) -> Option<StationPositions> {
        self.finish_with_stats().0
    }

    /// [`StationFinder::finish`] and the final statistics.
    pub fn finish_with_stats(mut self) -> (Option<StationPositions>, FinderStats) {
        let last = self.end_station();
        (last, self.stats)
    }

    /// The frame angle of a sample and where it came from (module doc), rad.
    fn angle_of(&self, s: &Sample) -> Option<(AngleSource, f64)> {
        if let Some(f) = s.frame_rad {
            return Some((AngleSource::FrameSensor, f));
        }
        let n = &s.accel_mps2;
        let horizontal = n.x.hypot(n.y);
        if horizontal > 0.0 && horizontal >= n.norm() * self.opts.min_toolface_inclination_rad.sin() {
            Some((AngleSource::Toolface, n.x.atan2(n.y)))
        } else {
            None
        }
    }

    /// The probe moved (or the stream ended): the rest in progress, then the station.
    fn end_station(&mut self) -> Option<StationPositions> {
        let mut out = self.close_dwell();
        if let Some(st) = self.station.take() {
            merge(&mut out, self.report(st));
        }
        out
    }

    /// Ends the run of samples at one angle; a rest goes to its station.
    fn close_dwell(&mut self) -> Option<StationPositions> {
        self.pending.clear();
        let d = self.dwell.take()?;
        let acc = d.acc?;
        if acc.t_last - acc.t_first < self.opts.min_rest_s {
            return None;
        }
        let rest = Rest {
            angle: acc.mean_angle(),
            arrival_s: d.t_first,
            departure_s: d.t_last + self.dt,
            acc,
        };
        self.add_rest(rest)
    }

    /// Places a rest in the station in progress (module doc, "Positions").
    fn add_rest(&mut self, rest: Rest) -> Option<StationPositions> {
        let Some(st) = self.station.as_mut() else {
            self.station = Some(StationAcc::new(rest));
            return None;
        };
        let rel = wrap_pi(rest.angle - st.reference);
        let k = (rel / FRAC_PI_2).round();
        if (rel - k * FRAC_PI_2).abs() > self.opts.position_tol_rad {
            self.stats.unclassified_rests += 1;
            return None;
        }
        let class = (k as i64).rem_euclid(4) as usize;
        if class == class_of(st.last) && rest.arrival_s - st.last_departure_s <= self.opts.merge_gap_s {
            st.put(st.last, rest);
            return None;
        }
        match (st.last + 1..=5).find(|&p| class_of(p) == class) {
            Some(p) => {
                st.put(p, rest);
                None
            }
            None => {
                let old = std::mem::replace(st, StationAcc::new(rest));
                self.report(old)
            }
        }
    }

    /// A finished station in the report form, or None for a lone rest.
    fn report(&mut self, st: StationAcc) -> Option<StationPositions> {
        if st.positions.iter().flatten().count() < 2 {
            self.stats.lone_rests += 1;
            return None;
        }
        self.reported += 1;
        let mut positions = Vec::new();
        let mut problems = Vec::new();
        let mut depth = Mean::default();
        for (i, p) in st.positions.iter().enumerate() {
            let position = i as u8 + 1;
            let Some(p) = p else {
                problems.push(StationProblem::MissingPosition { position });
                continue;
            };
            let held_s = p.departure_s - p.arrival_s;
            if let Some(tau) = self.opts.tau_s {
                if held_s < tau * (1.0 - self.opts.tau_slack) {
                    problems.push(StationProblem::ShortPosition {
                        position,
                        duration_s: held_s,
                        wanted_s: tau,
                    });
                }
            }
            depth.merge(&p.acc.depth);
            let mean = p.acc.mean(position, self.dt);
            self.stats.averaged += mean.samples.unwrap_or(0) as u64;
            self.stats.rejected += mean.rejected.unwrap_or(0) as u64;
            positions.push(mean);
        }
        let mut st = StationPositions {
            station: self.reported,
            md_m: if depth.n > 0 { depth.mean() } else { 0.0 },
            positions,
            problems,
        };
        let outliers = st.outlier_problems();
        st.problems.extend(outliers);
        Some(st)
    }
}

/// Keeps an emitted station. The finder emits at most one per sample: a rest that
/// breaks a station starts a new one of one rest, which is not a station if it ends at
/// once.
fn merge(out: &mut Option<StationPositions>, new: Option<StationPositions>) {
    debug_assert!(out.is_none() || new.is_none(), "two stations from one sample");
    if out.is_none() {
        *out = new;
    }
}

/// [`wrap_pi`] for the per-sample differences, which are nearly always within one turn:
/// a compare instead of a floating-point remainder.
#[inline]
fn wrap_near(d: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..PI).contains(&d) {
        d
    } else if (PI..3.0 * PI).contains(&d) {
        d - TAU
    } else if (-3.0 * PI..-PI).contains(&d) {
        d + TAU
    } else {
        wrap_pi(d)
    }
}

/// The angle class (multiple of 90 deg) of position 1..=5: 0, 90, 180, 270, 0.
fn class_of(position: usize) -> usize {
    (position - 1) % 4
}

/// A running mean.
#[derive(Debug, Clone, Default)]
struct Mean {
    n: u64,
    sum: f64,
}

impl Mean {
    fn add(&mut self, x: f64) {
        self.n += 1;
        self.sum += x;
    }

    fn merge(&mut self, o: &Mean) {
        self.n += o.n;
        self.sum += o.sum;
    }

    fn mean(&self) -> f64 {
        self.sum / self.n.max(1) as f64
    }
}

/// A run of samples at one frame angle.
#[derive(Debug, Clone)]
struct Dwell {
    t_first: f64,
    t_last: f64,
    /// The smoothed angle of every sample of the run (unwrapped), rad.
    anchor: Mean,
    /// Since when the frame and the probe are still, s.
    still_since: Option<f64>,
    /// The averaged samples.
    acc: Option<Acc>,
}

impl Dwell {
    fn new(t: f64) -> Self {
        Dwell {
            t_first: t,
            t_last: t,
            anchor: Mean::default(),
            still_since: None,
            acc: None,
        }
    }

    /// Averages one sample; `angle` unwrapped, `frame` the sensor's reading, rad.
    fn average(&mut self, s: &Sample, angle: f64, frame: Option<f64>, depth: Option<f64>, max_s: Option<f64>) {
        if let (Some(a), Some(max)) = (&self.acc, max_s) {
            if s.t_s - a.t_first > max {
                return;
            }
        }
        let a = self.acc.get_or_insert_with(|| Acc::first(s, angle, frame));
        a.n += 1;
        a.t_last = s.t_s;
        a.gyro += s.gyro_rps;
        a.accel += s.accel_mps2;
        a.dangle += angle - a.angle0;
        let mut frame_rel = f64::NAN;
        if let (Some(f0), Some(f)) = (a.frame0, frame) {
            frame_rel = wrap_near(f - f0);
            a.dframe.add(frame_rel);
        }
        a.robust.push([
            s.gyro_rps,
            s.accel_mps2.x,
            s.accel_mps2.y,
            s.accel_mps2.z,
            s.t_s,
            frame_rel,
        ]);
        if let Some(d) = depth {
            a.depth.add(d);
        }
    }
}

/// Sums of the averaged samples of a rest (or of a position: rests merged).
#[derive(Debug, Clone)]
struct Acc {
    n: u64,
    t_first: f64,
    t_last: f64,
    gyro: f64,
    accel: Vector3<f64>,
    /// Unwrapped angle relative to `angle0`, rad (for the class of the rest).
    angle0: f64,
    dangle: f64,
    /// Frame sensor reading relative to `frame0`, rad (reported); None without a sensor.
    frame0: Option<f64>,
    dframe: Mean,
    depth: Mean,
    /// The averaged samples' values, for the robust mean.
    robust: Robust,
}

impl Acc {
    fn first(s: &Sample, angle: f64, frame: Option<f64>) -> Self {
        Acc {
            n: 0,
            t_first: s.t_s,
            t_last: s.t_s,
            gyro: 0.0,
            accel: Vector3::zeros(),
            angle0: angle,
            dangle: 0.0,
            frame0: frame,
            dframe: Mean::default(),
            depth: Mean::default(),
            robust: Robust::default(),
        }
    }

    fn mean_angle(&self) -> f64 {
        self.angle0 + self.dangle / self.n as f64
    }

    fn merge(&mut self, o: &Acc) {
        self.dangle += o.dangle + (o.angle0 - self.angle0) * o.n as f64;
        let mut frame_offset = None;
        if let (Some(f0), Some(g0)) = (self.frame0, o.frame0) {
            frame_offset = Some(wrap_pi(g0 - f0));
            self.dframe.n += o.dframe.n;
            self.dframe.sum += o.dframe.sum + wrap_pi(g0 - f0) * o.dframe.n as f64;
        }
        self.n += o.n;
        self.t_first = self.t_first.min(o.t_first);
        self.t_last = self.t_last.max(o.t_last);
        self.gyro += o.gyro;
        self.accel += o.accel;
        self.depth.merge(&o.depth);
        self.robust.merge(&o.robust, frame_offset);
    }

    /// The position average; `dt` is the sample interval (the window of one sample).
    ///
    /// The mean is robust ([`Robust`]): a sample further than [`OUTLIER_SIGMAS`] robust
    /// sigmas from the position's median on any of its four rate channels (the gyro, each
    /// accelerometer axis) is left out of the position and counted (`rejected`): out of the
    /// gyro and accelerometer means, the frame angle's mean and the window (mid-time and
    /// duration: the kept samples' span and one sample interval), so that everything the
    /// solver reads of the position describes the same samples. The depth is the station's,
    /// from every sample.
    fn mean(&self, position: u8, dt: f64) -> PositionMean {
        let n = self.n as f64;
        let frame = |sum: f64, count: u64| self.frame0.filter(|_| count > 0).map(|f0| f0 + sum / count as f64);
        let Some(k) = self.robust.kept() else {
            // Nothing left out: the running sums, to the last bit.
            let duration_s = if self.n > 1 {
                (self.t_last - self.t_first) * n / (n - 1.0)
            } else {
                dt
            };
            return PositionMean {
                position,
                t_s: 0.5 * (self.t_first + self.t_last),
                frame_rad: frame(self.dframe.sum, self.dframe.n),
                gyro_rps: self.gyro / n,
                accel_mps2: self.accel / n,
                samples: Some(self.n as usize),
                duration_s: Some(duration_s),
                rejected: Some(0),
            };
        };
        let m = k.n as f64;
        // One sample interval: the mean over the whole window.
        let interval = if self.n > 1 {
            (self.t_last - self.t_first) / (n - 1.0)
        } else {
            dt
        };
        PositionMean {
            position,
            t_s: 0.5 * (k.t_first + k.t_last),
            frame_rad: frame(k.frame_sum, k.frame_n),
            gyro_rps: k.sum[0] / m,
            accel_mps2: Vector3::new(k.sum[1], k.sum[2], k.sum[3]) / m,
            samples: Some(k.n as usize),
            duration_s: Some(k.t_last - k.t_first + interval),
            rejected: Some(k.rejected as usize),
        }
    }
}

/// A sample is an outlier of its position when one of its rate channels (the gyro, each
/// accelerometer axis) lies further than this many robust sigmas from the channel's
/// median over the position. On Gaussian noise that leaves out 2e-9 of the samples of a
/// channel; a sample kept just inside it moves a mean of n samples by at most
/// `6 / sqrt(n)` of the mean's own sigma.
pub const OUTLIER_SIGMAS: f64 = 6.0;

/// The robust sigma of a channel is the median absolute deviation from its median times
/// this (the MAD's ratio to the sigma of a normal distribution).
pub const MAD_TO_SIGMA: f64 = 1.4826;

/// The robust sigmas' floors, in SI: the gyro's 0.1 deg/h (rad/s), the accelerometers'
/// 1e-5 g (m/s^2). A channel quantised coarser than its noise (a median absolute deviation
/// of 0), or noise-free simulated data, must not see its last digit as an outlier; every
/// probe's per-sample noise lies above them (ARW 0.001 deg/sqrt(h) at 1 Hz is 0.06 deg/h,
/// where the floor makes the test one of 10 sigmas).
pub const ROBUST_SIGMA_FLOOR: [f64; 4] = [
    0.1 * crate::units::RPS_PER_DPH,
    1e-5 * crate::units::STANDARD_GRAVITY_MPS2,
    1e-5 * crate::units::STANDARD_GRAVITY_MPS2,
    1e-5 * crate::units::STANDARD_GRAVITY_MPS2,
];

/// Fewer samples than this make no robust statistics: nothing is left out.
const ROBUST_MIN_SAMPLES: usize = 10;

/// The values a position keeps for its robust mean: at most this many (1.5 MiB); the
/// median and sigma of the first this many judge the rest of a longer position, so memory
/// stays bounded however long the frame rests (a position is 200 to 40 000 samples).
const ROBUST_CAP: usize = 1 << 15;

/// One averaged sample: gyro (rad/s), accelerometers x, y, z (m/s^2), time (s), frame
/// angle relative to the rest's first reading (rad; NaN without a frame sensor). The first
/// four are judged.
type Values = [f64; 6];
const JUDGED: usize = 4;

/// The averaged samples of a position, for its robust mean.
#[derive(Debug, Clone, Default)]
struct Robust {
    /// The values, in sample order, until [`ROBUST_CAP`].
    buf: Vec<Values>,
    /// Past the cap: the judgement fixed from the first values, and what it kept.
    frozen: Option<Judged>,
}

/// Values judged against a median and a robust sigma per rate channel: the kept ones
/// summed, their time span, the count left out.
#[derive(Debug, Clone)]
struct Judged {
    median: [f64; JUDGED],
    sigma: [f64; JUDGED],
    n: u64,
    sum: [f64; JUDGED],
    t_first: f64,
    t_last: f64,
    frame_sum: f64,
    frame_n: u64,
    rejected: u64,
}

impl Judged {
    /// A judgement by `median` and `sigma`, nothing judged yet.
    fn by(median: [f64; JUDGED], sigma: [f64; JUDGED]) -> Judged {
        Judged {
            median,
            sigma,
            n: 0,
            sum: [0.0; JUDGED],
            t_first: f64::INFINITY,
            t_last: f64::NEG_INFINITY,
            frame_sum: 0.0,
            frame_n: 0,
            rejected: 0,
        }
    }

    /// The judgement of `values` by their own median and robust sigma (none with fewer
    /// than [`ROBUST_MIN_SAMPLES`]: an infinite sigma).
    fn of(values: &[Values]) -> Judged {
        let mut median = [0.0; JUDGED];
        let mut sigma = [f64::INFINITY; JUDGED];
        if values.len() >= ROBUST_MIN_SAMPLES {
            let mut col = Vec::with_capacity(values.len());
            for c in 0..JUDGED {
                col.clear();
                col.extend(values.iter().map(|v| v[c]));
                let m = median_of(&mut col);
                col.iter_mut().for_each(|x| *x = (*x - m).abs());
                median[c] = m;
                sigma[c] = (MAD_TO_SIGMA * median_of(&mut col)).max(ROBUST_SIGMA_FLOOR[c]);
            }
        }
        Judged::by(median, sigma)
    }

    fn judge(&mut self, v: &Values) {
        let outlier = (0..JUDGED).any(|c| (v[c] - self.median[c]).abs() > OUTLIER_SIGMAS * self.sigma[c]);
        if outlier {
            self.rejected += 1;
            return;
        }
        self.n += 1;
        for (s, x) in self.sum.iter_mut().zip(v) {
            *s += x;
        }
        self.t_first = self.t_first.min(v[4]);
        self.t_last = self.t_last.max(v[4]);
        if !v[5].is_nan() {
            self.frame_sum += v[5];
            self.frame_n += 1;
        }
    }

    /// Adds what `o` kept and left out; its frame angles shifted by `frame_offset` (None:
    /// they are dropped, as the plain mean drops them).
    fn add(&mut self, o: &Judged, frame_offset: Option<f64>) {
        self.n += o.n;
        self.rejected += o.rejected;
        for (s, x) in self.sum.iter_mut().zip(&o.sum) {
            *s += x;
        }
        self.t_first = self.t_first.min(o.t_first);
        self.t_last = self.t_last.max(o.t_last);
        if let Some(d) = frame_offset {
            self.frame_sum += o.frame_sum + d * o.frame_n as f64;
            self.frame_n += o.frame_n;
        }
    }
}

/// The median of `xs` (reordered): the middle value, the mean of the two middle ones for
/// an even count.
fn median_of(xs: &mut [f64]) -> f64 {
    let n = xs.len();
    let (_, hi, _) = xs.select_nth_unstable_by(n / 2, f64::total_cmp);
    let hi = *hi;
    if n % 2 == 1 {
        return hi;
    }
    let lo = xs[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lo + hi)
}

impl Robust {
    fn push(&mut self, v: Values) {
        match &mut self.frozen {
            Some(j) => j.judge(&v),
            None => {
                self.buf.push(v);
                if self.buf.len() >= ROBUST_CAP {
                    self.freeze(None);
                }
            }
        }
    }

    /// Judges the values kept so far by `by`'s median and sigma (another judgement),
    /// else by their own, and judges every later value as it comes.
    fn freeze(&mut self, by: Option<&Judged>) {
        let mut j = match by {
            Some(b) => Judged::by(b.median, b.sigma),
            None => Judged::of(&self.buf),
        };
        for v in &self.buf {
            j.judge(v);
        }
        self.buf = Vec::new();
        self.frozen = Some(j);
    }

    /// Another rest's values joined to this position's, its frame angles shifted by
    /// `frame_offset` to this rest's reference (None: dropped).
    fn merge(&mut self, o: &Robust, frame_offset: Option<f64>) {
        if let (None, Some(of)) = (&self.frozen, &o.frozen) {
            self.freeze(Some(of));
        }
        for v in &o.buf {
            let mut v = *v;
            v[5] = frame_offset.map_or(f64::NAN, |d| v[5] + d);
            self.push(v);
        }
        if let (Some(j), Some(of)) = (&mut self.frozen, &o.frozen) {
            j.add(of, frame_offset);
        }
    }

    /// What the judgement kept and left out; None when nothing was left out (the
    /// caller's running sums are then the mean).
    fn kept(&self) -> Option<Judged> {
        let j = match &self.frozen {
            Some(j) => j.clone(),
            None => {
                let mut j = Judged::of(&self.buf);
                for v in &self.buf {
                    j.judge(v);
                }
                j
            }
        };
        (j.rejected > 0 && j.n > 0).then_some(j)
    }
}

/// A still sample waiting out the guard time.
#[derive(Debug, Clone)]
struct Pending {
    s: Sample,
    angle: f64,
    frame: Option<f64>,
    depth: Option<f64>,
}

/// A finished rest.
#[derive(Debug, Clone)]
struct Rest {
    /// Mean unwrapped angle of the averaged samples, rad.
    angle: f64,
    arrival_s: f64,
    departure_s: f64,
    acc: Acc,
}

/// One position of a station in progress: its rests merged.
#[derive(Debug, Clone)]
struct PositionAcc {
    arrival_s: f64,
    departure_s: f64,
    acc: Acc,
}

/// A station in progress.
#[derive(Debug, Clone)]
struct StationAcc {
    /// The angle of the first rest (position 1), rad, unwrapped.
    reference: f64,
    positions: [Option<PositionAcc>; 5],
    /// The last position filled, 1..=5.
    last: usize,
    last_departure_s: f64,
}

impl StationAcc {
    fn new(rest: Rest) -> Self {
        let mut st = StationAcc {
            reference: rest.angle,
            positions: Default::default(),
            last: 1,
            last_departure_s: rest.departure_s,
        };
        st.put(1, rest);
        st
    }

    /// Adds `rest` to position `p` (1..=5), merging with what it holds.
    fn put(&mut self, p: usize, rest: Rest) {
        self.last = p;
        self.last_departure_s = rest.departure_s;
        match &mut self.positions[p - 1] {
            Some(pa) => {
                pa.departure_s = rest.departure_s;
                pa.acc.merge(&rest.acc);
            }
            slot @ None => {
                *slot = Some(PositionAcc {
                    arrival_s: rest.arrival_s,
                    departure_s: rest.departure_s,
                    acc: rest.acc,
                })
            }
        }
    }
}

/// The samples of the last `window` seconds (at least [`RateWindow::MIN_LEN`]), split
/// into an older and a newer half with running sums, for O(1) rates and means.
#[derive(Debug, Clone, Default)]
struct RateWindow {
    /// (t - t_base, angle, depth).
    buf: VecDeque<[f64; 3]>,
    /// `buf[..mid]` is the older half.
    mid: usize,
    old: [f64; 3],
    new: [f64; 3],
    t_base: f64,
    pushes: u32,
}

impl RateWindow {
    const MIN_LEN: usize = 4;
    /// Bounds memory at very high sample rates (the window then covers less time).
    const MAX_LEN: usize = 1 << 14;

    fn clear(&mut self) {
        self.buf.clear();
        self.mid = 0;
        self.old = [0.0; 3];
        self.new = [0.0; 3];
    }

    fn push(&mut self, t: f64, angle: f64, depth: f64, window_s: f64) {
        if self.buf.is_empty() {
            self.t_base = t;
        }
        let e = [t - self.t_base, angle, depth];
        self.buf.push_back(e);
        add(&mut self.new, &e, 1.0);
        while self.buf.len() > Self::MAX_LEN
            || (self.buf.len() > Self::MIN_LEN && self.buf.front().is_some_and(|f| f[0] < e[0] - window_s))
        {
            self.pop_front();
        }
        self.rebalance();
        self.pushes = self.pushes.wrapping_add(1);
        // Running sums drift by rounding over millions of updates: recompute now and then.
        if self.pushes % 4096 == 0 {
            self.old = [0.0; 3];
            self.new = [0.0; 3];
            for (i, e) in self.buf.iter().enumerate() {
                add(if i < self.mid { &mut self.old } else { &mut self.new }, e, 1.0);
            }
        }
    }

    fn pop_front(&mut self) {
        if let Some(e) = self.buf.pop_front() {
            if self.mid > 0 {
                add(&mut self.old, &e, -1.0);
                self.mid -= 1;
            } else {
                add(&mut self.new, &e, -1.0);
            }
        }
    }

    fn rebalance(&mut self) {
        let want = self.buf.len() / 2;
        while self.mid < want {
            let e = self.buf[self.mid];
            add(&mut self.new, &e, -1.0);
            add(&mut self.old, &e, 1.0);
            self.mid += 1;
        }
        while self.mid > want {
            self.mid -= 1;
            let e = self.buf[self.mid];
            add(&mut self.old, &e, -1.0);
            add(&mut self.new, &e, 1.0);
        }
    }

    /// (angle rate, depth rate) between the halves' means, rad/s and m/s; None until the
    /// window spans half its length.
    fn rates(&self, window_s: f64) -> Option<(f64, f64)> {
        let n = self.buf.len();
        let span = self.buf.back()?[0] - self.buf.front()?[0];
        if n < Self::MIN_LEN || span < 0.5 * window_s {
            return None;
        }
        let (no, nn) = (self.mid as f64, (n - self.mid) as f64);
        let dt = self.new[0] / nn - self.old[0] / no;
        if dt <= 0.0 {
            return None;
        }
        Some((
            (self.new[1] / nn - self.old[1] / no) / dt,
            (self.new[2] / nn - self.old[2] / no) / dt,
        ))
    }

    /// The mean angle of the newer half (the smoothed current angle), rad.
    fn recent_mean(&self) -> Option<f64> {
        let nn = self.buf.len() - self.mid;
        (self.buf.len() >= Self::MIN_LEN).then(|| self.new[1] / nn as f64)
    }
}

fn add(sum: &mut [f64; 3], e: &[f64; 3], sign: f64) {
    for (s, x) in sum.iter_mut().zip(e) {
        *s += sign * x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{dph_to_rps, rps_to_dph};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    const G: f64 = 9.81;

    /// A probe that holds, turns its frame and moves, sampled at `rate` Hz. The gyro
    /// reads a known function of the frame angle, so an average polluted by turning
    /// samples shows.
    struct Probe {
        t: f64,
        dt: f64,
        depth: Option<f64>,
        frame_deg: f64,
        /// Inclination and housing toolface, deg (the accelerometers see the frame turn).
        inc_deg: f64,
        tf_deg: f64,
        frame_sensor: bool,
        noise: Option<(f64, f64)>,
        rng: rand_chacha::ChaCha8Rng,
        out: Vec<Sample>,
    }

    /// The gyro reading at rest at a frame angle, deg/h.
    fn gyro_dph_at(frame_deg: f64) -> f64 {
        5.0 + 8.0 * (frame_deg.to_radians() + 0.3).sin()
    }

    impl Probe {
        fn new(rate: f64) -> Self {
            Probe {
                t: 0.0,
                dt: 1.0 / rate,
                depth: Some(250.0),
                frame_deg: 0.0,
                inc_deg: 10.0,
                tf_deg: 30.0,
                frame_sensor: true,
                noise: None,
                rng: rand_chacha::ChaCha8Rng::seed_from_u64(7),
                out: Vec::new(),
            }
        }

        fn sample(&mut self) {
            let (frame_noise, accel_noise) = self.noise.unwrap_or((0.0, 0.0));
            let mut n = |s: f64| {
                if s > 0.0 {
                    Normal::new(0.0, s).unwrap().sample(&mut self.rng)
                } else {
                    0.0
                }
            };
            let psi = (self.tf_deg + self.frame_deg).to_radians();
            let th = self.inc_deg.to_radians();
            let accel = Vector3::new(th.sin() * psi.sin(), th.sin() * psi.cos(), th.cos()) * G
                + Vector3::new(n(accel_noise), n(accel_noise), n(accel_noise));
            let frame = (self.frame_deg + n(frame_noise)).rem_euclid(360.0).to_radians();
            self.out.push(Sample {
                t_s: self.t,
                depth_m: self.depth,
                frame_rad: self.frame_sensor.then_some(frame),
                gyro_rps: dph_to_rps(gyro_dph_at(self.frame_deg)),
                accel_mps2: accel,
                temp_c: None,
            });
            self.t += self.dt;
        }

        fn hold(&mut self, secs: f64) -> &mut Self {
            for _ in 0..(secs / self.dt).round() as usize {
                self.sample();
            }
            self
        }

        /// Turns the frame by `by_deg` at a constant rate over `secs`.
        fn turn(&mut self, by_deg: f64, secs: f64) -> &mut Self {
            let n = (secs / self.dt).round() as usize;
            for _ in 0..n {
                self.frame_deg += by_deg / n as f64;
                self.sample();
            }
            self
        }

        fn move_by(&mut self, metres: f64, speed: f64) -> &mut Self {
            let n = (metres.abs() / speed / self.dt).round() as usize;
            for _ in 0..n {
                self.depth = self.depth.map(|d| d + metres / n as f64);
                self.tf_deg += 0.5; // the housing turns a little on the way
                self.sample();
            }
            self
        }

        /// A full station: 0, 90, 180, 270 and back by `last_turn_deg` (-270 or +90).
        fn station(&mut self, tau: f64, last_turn_deg: f64) -> &mut Self {
            self.hold(tau);
            for _ in 0..3 {
                self.turn(90.0, 3.0).hold(tau);
            }
            self.turn(last_turn_deg, 3.0 * last_turn_deg.abs() / 90.0).hold(tau)
        }
    }

    fn find(samples: &[Sample], opts: FinderOptions) -> (Vec<StationPositions>, FinderStats) {
        let mut f = StationFinder::new(opts);
        let mut found: Vec<StationPositions> = samples.iter().filter_map(|s| f.push(s)).collect();
        let (last, stats) = f.finish_with_stats();
        found.extend(last);
        (found, stats)
    }

    fn tau(t: f64) -> FinderOptions {
        FinderOptions {
            tau_s: Some(t),
            ..Default::default()
        }
    }

    /// The averages are the rest values exactly: no sample of a turn got in.
    fn assert_clean(st: &StationPositions, start_deg: f64) {
        for p in &st.positions {
            let nominal = start_deg + 90.0 * ((p.position as f64 - 1.0) % 4.0);
            let frame = p.frame_rad.map(|f| wrap_pi(f - nominal.to_radians()).to_degrees());
            assert!(frame.map_or(true, |f| f.abs() < 1e-9), "{p:?}");
            let want = gyro_dph_at(nominal);
            assert!(
                (rps_to_dph(p.gyro_rps) - want).abs() < 1e-9,
                "position {}: {p:?}",
                p.position
            );
        }
    }

    #[test]
    fn finds_two_stations_separated_by_a_move() {
        let mut p = Probe::new(20.0);
        p.hold(5.0)
            .station(10.0, -270.0)
            .move_by(30.0, 1.0)
            .hold(2.0)
            .station(10.0, 90.0)
            .hold(1.0);
        let (found, stats) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 2, "{found:#?}");
        for (st, md) in found.iter().zip([250.0, 280.0]) {
            assert!(st.is_complete() && st.problems.is_empty(), "{st:#?}");
            assert!((st.md_m - md).abs() < 1e-9);
            assert_clean(st, 0.0);
            for w in st.positions[1..].windows(2) {
                // Mid-times 13 s apart (10 s held + 3 s turn; the turn back is longer).
                if w[1].position == 5 {
                    continue;
                }
                assert!((w[1].t_s - w[0].t_s - 13.0).abs() < 0.6, "{w:?}");
            }
            // Settle and guard (0.5 s each) and the still detector's lag (<= half a
            // window) are not averaged.
            let d = st.positions[1].duration_s.unwrap();
            assert!((8.4..=9.1).contains(&d), "{d}");
        }
        assert_eq!(found[0].station, 1);
        assert_eq!(found[1].station, 2);
        // The first station's position 1 is preceded by 5 s at rest: part of it.
        assert!(found[0].positions[0].duration_s.unwrap() > 13.0);
        assert_eq!(stats.lone_rests, 0);
        assert_eq!(
            stats.averaged,
            found
                .iter()
                .flat_map(|s| &s.positions)
                .map(|p| p.samples.unwrap() as u64)
                .sum::<u64>()
        );
    }

    #[test]
    fn position_five_by_turning_on_to_360() {
        let mut p = Probe::new(20.0);
        p.frame_deg = 350.0; // the reference is the first rest, whatever its angle
        p.station(10.0, 90.0);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 1);
        assert!(
            found[0].is_complete() && found[0].problems.is_empty(),
            "{:#?}",
            found[0]
        );
        assert_clean(&found[0], 350.0);
    }

    #[test]
    fn missing_position_is_reported() {
        let mut p = Probe::new(20.0);
        p.hold(10.0)
            .turn(90.0, 3.0)
            .hold(10.0)
            .turn(180.0, 6.0)
            .hold(10.0)
            .turn(-270.0, 9.0)
            .hold(10.0);
        p.move_by(10.0, 1.0);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 1);
        let st = &found[0];
        let got: Vec<u8> = st.positions.iter().map(|p| p.position).collect();
        assert_eq!(got, vec![1, 2, 4, 5]);
        assert_eq!(st.problems, vec![StationProblem::MissingPosition { position: 3 }]);
        assert_clean(st, 0.0);
    }

    #[test]
    fn short_position_is_reported() {
        let mut p = Probe::new(20.0);
        p.hold(10.0).turn(90.0, 3.0).hold(10.0).turn(90.0, 3.0).hold(4.0);
        p.turn(90.0, 3.0).hold(10.0).turn(-270.0, 9.0).hold(10.0);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 1);
        let st = &found[0];
        assert_eq!(st.positions.len(), 5);
        match st.problems.as_slice() {
            [StationProblem::ShortPosition {
                position: 3,
                duration_s,
                wanted_s,
            }] => {
                assert!((duration_s - 4.0).abs() < 0.2, "{duration_s}");
                assert_eq!(*wanted_s, 10.0);
            }
            other => panic!("{other:?}"),
        }
        // Without a tau nothing is short.
        let (found, _) = find(&p.out, FinderOptions::default());
        assert!(found[0].problems.is_empty());
    }

    #[test]
    fn rest_jitter_neither_splits_nor_pollutes_a_position() {
        let mut p = Probe::new(50.0);
        p.hold(10.0).turn(90.0, 3.0).hold(4.0);
        // The frame kicks 3 deg for 0.3 s and comes back.
        p.frame_deg += 3.0;
        p.hold(0.3);
        p.frame_deg -= 3.0;
        p.hold(6.0)
            .turn(90.0, 3.0)
            .hold(10.0)
            .turn(90.0, 3.0)
            .hold(10.0)
            .turn(-270.0, 9.0)
            .hold(10.0);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 1, "{found:#?}");
        let st = &found[0];
        assert!(st.is_complete() && st.problems.is_empty(), "{st:#?}");
        assert_clean(st, 0.0);
        // Position 2 lost the kick and a settle after it.
        let (n2, n3) = (st.positions[1].samples.unwrap(), st.positions[2].samples.unwrap());
        assert!(n2 < n3 && n2 + 100 > n3, "{n2} {n3}");
    }

    #[test]
    fn a_log_ending_mid_station_reports_what_it_has() {
        let mut p = Probe::new(20.0);
        p.hold(10.0)
            .turn(90.0, 3.0)
            .hold(10.0)
            .turn(90.0, 3.0)
            .hold(10.0)
            .turn(45.0, 1.5);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 1);
        assert_eq!(
            found[0].problems,
            vec![
                StationProblem::MissingPosition { position: 4 },
                StationProblem::MissingPosition { position: 5 }
            ]
        );
        assert_clean(&found[0], 0.0);
    }

    #[test]
    fn noisy_sensors_still_give_clean_positions() {
        let mut p = Probe::new(100.0);
        p.noise = Some((0.02, 2e-4 * G));
        p.station(10.0, -270.0).move_by(5.0, 0.5).station(10.0, -270.0);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 2, "{found:#?}");
        for st in &found {
            assert!(st.is_complete() && st.problems.is_empty(), "{st:#?}");
            for q in &st.positions {
                let nominal = 90.0 * ((q.position as f64 - 1.0) % 4.0);
                assert!((rps_to_dph(q.gyro_rps) - gyro_dph_at(nominal)).abs() < 1e-9);
                assert!(wrap_pi(q.frame_rad.unwrap() - nominal.to_radians()).abs() < 0.01f64.to_radians());
            }
        }
    }

    #[test]
    fn without_frame_sensor_the_toolface_finds_rests() {
        let mut p = Probe::new(100.0);
        p.frame_sensor = false;
        p.noise = Some((0.0, 2e-4 * G));
        p.inc_deg = 5.0;
        p.station(10.0, -270.0).move_by(5.0, 0.5).station(10.0, 90.0);
        let (found, stats) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 2, "{found:#?}");
        for st in &found {
            assert!(st.is_complete() && st.problems.is_empty(), "{st:#?}");
            assert!(st.positions.iter().all(|q| q.frame_rad.is_none()));
            assert_clean(st, 0.0);
        }
        assert_eq!(stats.no_angle, 0);
    }

    #[test]
    fn vertical_without_frame_sensor_finds_nothing_and_says_so() {
        let mut p = Probe::new(20.0);
        p.frame_sensor = false;
        p.inc_deg = 0.5;
        p.station(10.0, -270.0);
        let (found, stats) = find(&p.out, tau(10.0));
        assert!(found.is_empty());
        assert_eq!(stats.no_angle, p.out.len() as u64);
    }

    #[test]
    fn a_pause_is_not_a_station_and_odd_angles_are_not_positions() {
        let mut p = Probe::new(20.0);
        p.hold(10.0).move_by(5.0, 1.0).hold(8.0).move_by(5.0, 1.0);
        p.hold(10.0)
            .turn(90.0, 3.0)
            .hold(10.0)
            .turn(45.0, 1.5)
            .hold(5.0)
            .turn(45.0, 1.5)
            .hold(10.0);
        let (found, stats) = find(&p.out, FinderOptions::default());
        assert_eq!(stats.lone_rests, 2);
        assert_eq!(stats.unclassified_rests, 1);
        assert_eq!(found.len(), 1);
        let got: Vec<u8> = found[0].positions.iter().map(|p| p.position).collect();
        assert_eq!(got, vec![1, 2, 3]);
        assert!((found[0].md_m - 260.0).abs() < 1e-9);
    }

    #[test]
    fn a_rest_that_fits_no_later_position_starts_the_next_station() {
        // No depth: two stations back to back, the second starting at 90 deg.
        let mut p = Probe::new(20.0);
        p.depth = None;
        p.station(10.0, -270.0).turn(90.0, 3.0).station(10.0, -270.0);
        let (found, _) = find(&p.out, tau(10.0));
        assert_eq!(found.len(), 2, "{found:#?}");
        assert!(found.iter().all(|s| s.is_complete() && s.problems.is_empty()));
        assert_eq!(found[0].md_m, 0.0);
        assert_clean(&found[1], 90.0);
    }

    #[test]
    fn memory_does_not_grow_with_the_stream() {
        // An hour-long rest at 1 kHz: the buffers stay bounded by the window and guard
        // times, whatever the length.
        let mut p = Probe::new(1000.0);
        let mut f = StationFinder::new(FinderOptions::default());
        let mut most = (0, 0);
        for _ in 0..360 {
            p.out.clear();
            p.hold(10.0);
            for s in &p.out {
                f.push(s);
                most = (most.0.max(f.window.buf.len()), most.1.max(f.pending.len()));
            }
        }
        assert!(most.0 <= 501 && most.1 <= 501, "{most:?}");
    }

    #[test]
    fn wrap_near_is_wrap_pi() {
        for i in -2000..2000 {
            let d = i as f64 * 0.01;
            assert!((wrap_near(d) - wrap_pi(d)).abs() < 1e-12, "{d}");
        }
    }

    #[test]
    fn rate_window_tracks_slope_and_mean() {
        let mut w = RateWindow::default();
        for i in 0..10_000 {
            let t = i as f64 * 0.01;
            w.push(t, 0.3 * t, 2.0 - 0.1 * t, 0.5);
        }
        let (ru, rd) = w.rates(0.5).unwrap();
        assert!((ru - 0.3).abs() < 1e-9 && (rd + 0.1).abs() < 1e-9, "{ru} {rd}");
        assert!(w.buf.len() <= 52);
        // The newer half's mean lags the newest sample by a quarter window.
        assert!((w.recent_mean().unwrap() - 0.3 * (99.99 - 0.125)).abs() < 0.01);
    }

    /// Gaussian values around `centre` with per-channel sigmas `sigma`, at 5 Hz, without a
    /// frame angle.
    fn gaussian(n: usize, centre: [f64; 4], sigma: [f64; 4], seed: u64) -> Vec<Values> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let z = Normal::new(0.0, 1.0).unwrap();
        (0..n)
            .map(|i| {
                let mut v = [0.0, 0.0, 0.0, 0.0, 0.2 * i as f64, f64::NAN];
                for c in 0..4 {
                    v[c] = centre[c] + sigma[c] * z.sample(&mut rng);
                }
                v
            })
            .collect()
    }

    fn constant(n: usize) -> Vec<Values> {
        (0..n)
            .map(|i| [CENTRE[0], CENTRE[1], CENTRE[2], CENTRE[3], 0.2 * i as f64, 0.0])
            .collect()
    }

    fn robust_of(values: &[Values]) -> Robust {
        let mut r = Robust::default();
        values.iter().for_each(|v| r.push(*v));
        r
    }

    const CENTRE: [f64; 4] = [3e-5, 0.1, -0.2, 9.8];
    /// A MEMS gyro at 5 Hz (1.3 deg/h a sample) and accelerometers at 4.5e-5 g a sample.
    const SIGMA: [f64; 4] = [6.5e-6, 4.4e-4, 4.4e-4, 4.4e-4];

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median_of(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_of(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median_of(&mut [7.0]), 7.0);
    }

    #[test]
    fn gaussian_noise_leaves_nothing_out() {
        // 2e6 channel values: at 6 robust sigmas about 0.004 would be left out by chance.
        let mut left_out = 0;
        for seed in 0..100 {
            let v = gaussian(5000, CENTRE, SIGMA, seed);
            left_out += robust_of(&v).kept().map_or(0, |k| k.rejected);
        }
        assert_eq!(left_out, 0);
    }

    #[test]
    fn one_spike_is_left_out_and_the_mean_is_that_of_the_others() {
        let mut v = gaussian(200, CENTRE, SIGMA, 7);
        let clean: f64 = v.iter().skip(1).map(|x| x[0]).sum::<f64>() / 199.0;
        // 1000 deg/h on the gyro of one sample.
        v[0][0] = dph_to_rps(1000.0);
        let k = robust_of(&v).kept().unwrap();
        assert_eq!((k.n, k.rejected), (199, 1));
        assert!((k.sum[0] / k.n as f64 - clean).abs() < 1e-18);
        // The window is the kept samples': the first one is gone.
        assert_eq!((k.t_first, k.t_last), (0.2, 0.2 * 199.0));
        // A spike on one accelerometer axis leaves the whole sample out.
        let mut v = gaussian(200, CENTRE, SIGMA, 8);
        v[50][2] += 0.05;
        assert_eq!(robust_of(&v).kept().map(|k| k.rejected), Some(1));
    }

    #[test]
    fn quantised_or_noise_free_channels_are_not_outliers() {
        // Every value the same but a few one step off: the median absolute deviation is 0,
        // and the floor keeps the last digit from being an outlier.
        let mut v = constant(400);
        for x in v.iter_mut().step_by(7) {
            x[0] += dph_to_rps(1e-4);
            x[3] += 1e-7 * 9.80665;
        }
        assert!(robust_of(&v).kept().is_none());
        // Too few samples for statistics: nothing is left out.
        let mut few = constant(ROBUST_MIN_SAMPLES - 1);
        few[0][0] = 1.0;
        assert!(robust_of(&few).kept().is_none());
    }

    #[test]
    fn a_long_position_is_judged_by_its_first_values_in_bounded_memory() {
        let mut v = gaussian(ROBUST_CAP + 5000, CENTRE, SIGMA, 9);
        v[ROBUST_CAP + 100][0] = dph_to_rps(-1000.0);
        v[10][1] = 5.0;
        let r = robust_of(&v);
        assert!(r.buf.is_empty() && r.frozen.is_some());
        let k = r.kept().unwrap();
        assert_eq!((k.n as usize, k.rejected), (v.len() - 2, 2));
    }

    #[test]
    fn merged_rests_are_judged_together() {
        let a = gaussian(300, CENTRE, SIGMA, 10);
        let mut b = gaussian(300, CENTRE, SIGMA, 11);
        b[3][0] = dph_to_rps(500.0);
        let mut r = robust_of(&a);
        r.merge(&robust_of(&b), None);
        let k = r.kept().unwrap();
        assert_eq!((k.n, k.rejected), (599, 1));
        // A frozen rest merged into a short one lends it its judgement.
        let long = gaussian(ROBUST_CAP, CENTRE, SIGMA, 12);
        let mut short = robust_of(&b);
        short.merge(&robust_of(&long), None);
        let k = short.kept().unwrap();
        assert_eq!((k.n as usize, k.rejected), (ROBUST_CAP + 299, 1));
    }

    #[test]
    fn the_finder_counts_and_flags_rejected_samples() {
        let mut p = Probe::new(10.0);
        p.noise = Some((0.01, 1e-4 * G));
        p.station(45.0, -270.0);
        // A spike in the middle of position 2, and 2 % of position 4's samples.
        let mid = |out: &[Sample], k: usize| out.iter().position(|s| s.t_s >= 48.0 * k as f64 + 22.0).unwrap();
        let (i2, i4) = (mid(&p.out, 1), mid(&p.out, 3));
        p.out[i2].gyro_rps += dph_to_rps(1000.0);
        for j in 0..10 {
            p.out[i4 + 3 * j].gyro_rps -= dph_to_rps(800.0);
        }
        let (st, stats) = find(&p.out, tau(45.0));
        assert_eq!(st.len(), 1, "{st:#?}");
        assert_eq!(stats.rejected, 11);
        let rejected: Vec<Option<usize>> = st[0].positions.iter().map(|m| m.rejected).collect();
        assert_eq!(rejected, [Some(0), Some(1), Some(0), Some(10), Some(0)]);
        assert_eq!(st[0].rejected(), Some(11));
        assert_eq!(
            st[0].problems,
            [StationProblem::Outliers {
                position: 4,
                rejected: 10,
                samples: st[0].positions[3].samples.unwrap()
            }]
        );
    }
}
