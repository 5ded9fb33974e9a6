//! Continuous mode (docs/METHOD.md section 5, paper eqs. 16-20): the azimuth integrated in time
//! from an initial point compassing while the probe runs, and stations every `step_m` of
//! depth. Pure and streaming: push samples in time order, constant memory apart from the
//! stations (and a per-block trace of one number triple, for the closure).
//!
//! # Pipeline
//!
//! 1. **Alignment.** Samples (calibrated) go to a [`StationFinder`] and a ring of the last
//!    [`ContinuousOptions::ring_s`] seconds until the finder reports the start station. Its
//!    compassing ([`solve_station`]) gives A0 (or `initial_azimuth_rad` overrides it), the
//!    gyro bias dw0 at position 1 and its drift dw1, which are removed from every later
//!    sample: `w = w_raw - dw0 - dw1 (t - t1)` (docs/METHOD.md section 3). The five positions
//!    also give the accelerometers' x and y biases (the true specific force turns with the
//!    frame, so their mean over 0, 90, 180, 270 deg is the bias), removed from the run when
//!    [`ContinuousOptions::station_accel_bias`] is set (beyond the paper). The run starts at
//!    the end of position 5; the ring's later samples are replayed.
//! 2. **Blocks.** Samples are averaged over `block_s` (a first low-pass, and the time step).
//! 3. **Smoothing.** Over +-`smooth_half_blocks` blocks, a local straight-line fit gives the
//!    specific force at the block's time (so theta and psi are low-passed) and the slope of
//!    theta: theta' from a smoothing differentiator, not a raw difference.
//! 4. **RK4.** Between block times, classic fourth-order Runge-Kutta on the azimuth rate
//!    (gyro on x):
//!    `A' = [theta' cpsi + Omega sphi stheta spsi - Omega cphi (sA cpsi - cA ctheta spsi) - wx] / (stheta spsi)`,
//!    the signals at the half step the mean of the two ends.
//! 5. **Degenerate sections.** Where `sin theta < sin(min_inclination)` the division is
//!    meaningless: the azimuth is held (`near_vertical`). Where `|sin psi| < min_sin_psi`
//!    the frame has lost the apsidal plane (a station's turns, a motor that could not
//!    follow): the azimuth is bridged with the last good dA/ds times the depth moved
//!    (`frame_off_apsidal`); the same bridge spans a gap in the samples longer than
//!    `gap_s` (`gap`). Depth that goes back against the run's direction by more than
//!    `reversal_tol_m` is flagged (`depth_reversal`); stations are only written when the
//!    depth passes a new grid line, so a stop or a reversal never repeats one.
//! 6. **Stations** at every multiple of `step_m` the depth passes (interpolated between
//!    block times), plus the run's first and last depth.
//!
//! # Predicted sigma (docs/METHOD.md eqs. 18-20)
//! `dA' = -dw / (stheta spsi)`: with a residual drift of sigma `sigma_dw` (the start
//! station's bias estimate and `residual_drift_rps`, fully correlated over the run) and a
//! drift-rate estimate error `sigma_dw1`,
//! `sigma_A^2 = sigma_A0^2 + (sigma_dw I1)^2 + (sigma_dw1 I2)^2 + I_acc^2`, `I1 = int dt/|stheta spsi|`,
//! `I2 = int |t - t1| dt/|stheta spsi|`, and `I_acc = int (|dA'/dpsi| sigma_psi + |dA'/dtheta| sigma_theta) dt`
//! the accelerometer biases' share (eqs. 8-9's toolface and inclination errors; summed as
//! if fully correlated, a bound), and `(sigma_s I_s)^2` the residual gyro scale factor's
//! (`gyro_scale`, `sigma_s`): a scale error `s` adds `s wx` to the corrected reading, so
//! `I_s = int wx dt / (stheta spsi)` (signed: the turn the gyro saw, earth rate included).
//! The closure below models the drift alone: its posterior sigma leaves these shares out.
//!
//! # Closure (beyond the paper)
//! Every later point station with an azimuth is an anchor. Over the stretch from the
//! previous anchor (or the start) the integration error is `e(t) = e_a + u (I1 - I1_a)`:
//! the error left at that anchor (sigma `s_a`) plus a constant residual drift (`u = -dw`,
//! sigma `sigma_dw`), and the mismatch `delta = A_integrated - A_station` at the anchor is
//! `e(I1_b) - eps_b`, `eps_b` the anchor's own compassing error (its predicted sigma).
//! Each station's azimuth is corrected by the least-squares (conditional mean) estimate
//! `E[e(t) | delta] = Cov(e(t), delta) / Var(delta) delta` and its sigma is the posterior
//! one. When the stations are much better than the drift this is the classic linear
//! redistribution (the whole mismatch, in proportion to I1); when they are as noisy as
//! the drift it averages the two stations instead of trusting the last. After the last
//! anchor its estimate holds and the sigma grows again with the drift.
//!
//! # Mid-run point stations
//! Every point station after the start is an output row of its own (flag `point_station`,
//! at its MD, with its own inclination, azimuth and sigmas; a grid row within the finder's
//! `depth_tol_m` of it gives way, its flags carried over; the start station's row is flagged
//! too). Without the closure, each such station also restarts the run: the integrated
//! azimuth is set to the station's compassed azimuth (when it has one: it is inclined
//! enough), the gyro bias and drift it measured replace the previous station's for the rest
//! of the run, and the predicted sigma grows again from the station's sigma (from the
//! sigma reached, when the station has no azimuth). A near-vertical stretch before such a
//! station therefore holds its azimuth up to the station and takes the station's answer
//! there. An incomplete station (a position missing) restarts nothing and gets its row only.
//! With the closure, the stations are anchors as below and nothing restarts; their
//! rows take the closure's estimate at the anchor (which combines the integrated and the
//! station's azimuth) and the station's own inclination.
//!
//! Conventions: docs/METHOD.md section 2; azimuths out in [0, 2 pi), inclination [0, pi],
//! toolface psi of the gyro frame (psi = 90 deg puts x on the high side).

use crate::core::compass::{solve_station, CompassOptions, StationSolution};
use crate::core::earth::Site;
use crate::core::sample::{Sample, StationPositions};
use crate::core::sensor::Calibration;
use crate::core::stations::{FinderOptions, StationFinder};
use crate::units::{wrap_2pi, wrap_pi};
use nalgebra::Vector3;
use std::collections::VecDeque;

/// Half-width of the depth's second difference that gives the winch's acceleration, blocks.
const ACCEL_HALF_BLOCKS: usize = 2;

/// Probe speeds below this are rest: the hole's azimuth at the probe cannot change, m/s.
const REST_SPEED_MPS: f64 = 0.005;

/// Settings of continuous processing (SI units). See the module doc for each one's role.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousOptions {
    /// Station spacing along measured depth, m (> 0).
    pub step_m: f64,
    /// Averaging block and integration step, s.
    pub block_s: f64,
    /// Half-width of the smoothing fit, in blocks.
    pub smooth_half_blocks: usize,
    /// Below this inclination the azimuth is held, rad.
    pub min_inclination_rad: f64,
    /// Below this |sin psi| the frame is off the apsidal plane.
    pub min_sin_psi: f64,
    /// A step in time longer than this between samples is a gap, s.
    pub gap_s: f64,
    /// Depth going back by more than this is a reversal, m.
    pub reversal_tol_m: f64,
    /// Overrides the start station's azimuth, rad.
    pub initial_azimuth_rad: Option<f64>,
    /// Remove the accelerometers' x, y biases found at the start station from the run.
    pub station_accel_bias: bool,
    /// Apply the closure at later point stations.
    pub closure: bool,
    /// 1-sigma drift the start station cannot see (for the predicted sigma), rad/s.
    pub residual_drift_rps: f64,
    /// Without a start station, alignment gives up once the depth has moved this far, m.
    pub align_move_m: f64,
    /// How much of the log is kept for replay while the start station is looked for, s.
    pub ring_s: f64,
    pub calibration: Calibration,
    pub compass: CompassOptions,
    pub finder: FinderOptions,
}

impl Default for ContinuousOptions {
    fn default() -> Self {
        ContinuousOptions {
            step_m: 10.0,
            block_s: 0.1,
            smooth_half_blocks: 5,
            min_inclination_rad: 3f64.to_radians(),
            min_sin_psi: 0.7,
            gap_s: 1.0,
            reversal_tol_m: 0.05,
            initial_azimuth_rad: None,
            station_accel_bias: true,
            closure: false,
            residual_drift_rps: crate::units::dph_to_rps(0.1 / 3.0),
            align_move_m: 2.0,
            ring_s: 120.0,
            calibration: Calibration::default(),
            compass: CompassOptions::default(),
            finder: FinderOptions::default(),
        }
    }
}

/// The QC flags; a station's [`ContinuousStation::flags`] are the conditions met since the
/// previous station (`near_vertical`, `frame_off_apsidal`, `depth_reversal`, `gap`) and the
/// row markers (`closure`, `point_station`).
pub use crate::core::qc::flag::Flag;

/// One output station of the run.
///
/// # Units
/// `md_m` metres; `t_s` seconds; angles radians: inclination [0, pi], azimuth [0, 2 pi),
/// toolface psi of the gyro frame [0, 2 pi); sigmas 1 sigma, radians. Always finite.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousStation {
    pub md_m: f64,
    pub t_s: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub toolface_rad: f64,
    /// Infinite from a near-vertical section on (the azimuth held there has no bound)
    /// until a point station re-anchors it.
    pub sigma_azimuth_rad: f64,
    pub sigma_inclination_rad: f64,
    /// What happened since the previous station, sorted, without repeats.
    pub flags: Vec<Flag>,
    /// The I1 integral at the station, s (for the closure).
    i1_s: f64,
}

/// A closure applied at a later point station.
#[derive(Debug, Clone, PartialEq)]
pub struct Closure {
    pub md_m: f64,
    /// Integrated minus station azimuth at the station, rad, (-pi, pi].
    pub mismatch_rad: f64,
    /// The constant drift that explains it, rad/s.
    pub drift_rps: f64,
}

/// The answer of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousResult {
    pub stations: Vec<ContinuousStation>,
    /// The point stations found (the start station first, when there is one).
    pub point_stations: Vec<StationSolution>,
    /// The same stations' positions as the finder averaged them (in the same order).
    pub point_positions: Vec<StationPositions>,
    pub closures: Vec<Closure>,
    /// Accelerometer x, y biases removed from the run, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
    pub samples: u64,
}

/// The station finder's options of a run: the given ones, with each position averaging
/// the averaging time and no more, so that the start station's last position ends where
/// the frame starts holding (`FinderOptions::max_rest_s`).
pub fn finder_options(opts: &ContinuousOptions) -> FinderOptions {
    FinderOptions {
        max_rest_s: opts.finder.max_rest_s.or(opts.finder.tau_s),
        ..opts.finder.clone()
    }
}

/// Why a run could not be processed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuousError {
    #[error("no samples")]
    NoSamples,
    #[error("no start station found (five frame positions before the run) and no initial azimuth given")]
    NoStartStation,
    #[error("the start station (md {md_m} m) gives no azimuth ({why}); give an initial azimuth")]
    StartUnsolved { md_m: f64, why: String },
    #[error("the run never moved: no stations")]
    NoRun,
    #[error("option {0}: must be a finite number > 0")]
    Options(&'static str),
}

/// The mean of the samples of one block.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    t_s: f64,
    md_m: f64,
    gyro_rps: f64,
    accel_mps2: Vector3<f64>,
    /// First block after a gap (or the first of the run).
    after_gap: bool,
}

/// A smoothed point the integrator steps through.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Point {
    t_s: f64,
    md_m: f64,
    theta: f64,
    psi: f64,
    theta_rate: f64,
    gyro_rps: f64,
    after_gap: bool,
}

#[derive(Debug, Clone, Copy, Default)]
struct BlockAcc {
    n: u32,
    t: f64,
    md: f64,
    gyro: f64,
    accel: Vector3<f64>,
}

/// The start station's corrections applied to every sample of the run.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Correction {
    bias_rps: f64,
    drift_rps_per_s: f64,
    t1_s: f64,
    accel_bias_mps2: Vector3<f64>,
}

impl Correction {
    /// The gyro bias removed at `t_s`, rad/s.
    fn gyro_rps(&self, t_s: f64) -> f64 {
        self.bias_rps + self.drift_rps_per_s * (t_s - self.t1_s)
    }

    fn apply(&self, s: &mut Sample) {
        s.gyro_rps -= self.gyro_rps(s.t_s);
        s.accel_mps2 -= self.accel_bias_mps2;
    }
}

/// The end of a station's last position (the middle of its rest plus half of it), s.
fn station_end_s(st: &StationPositions) -> f64 {
    let t1 = st.positions.first().map_or(0.0, |p| p.t_s);
    st.positions
        .last()
        .map_or(t1, |p| p.t_s + 0.5 * p.duration_s.unwrap_or(0.0))
}

/// The running integration.
#[derive(Debug, Clone)]
struct Integrator {
    site: Site,
    prev: Option<Point>,
    azimuth_rad: f64,
    /// Last good dA/ds, rad/m (the bridge).
    dads: f64,
    i1: f64,
    i2: f64,
    t1_s: f64,
    flags: Vec<Flag>,
    dir: f64,
    md0: f64,
    frontier: f64,
    next_grid: f64,
    sigma0: f64,
    sigma_dw: f64,
    sigma_dw1: f64,
    sigma_inc: f64,
    /// 1-sigma accelerometer bias left in the run: x and y (across the probe), z, m/s^2.
    sigma_accel_xy: f64,
    sigma_accel_z: f64,
    /// The azimuth error the accelerometer biases integrate to (taken fully correlated:
    /// a bound), rad.
    i_acc: f64,
    /// `int wx / (stheta spsi) dt` (signed), rad: the azimuth error per unit residual
    /// gyro scale-factor error, since `dA'/dwx = -1/(stheta spsi)` and a scale error `s`
    /// adds `s wx` to the corrected reading.
    i_scale: f64,
    /// 1-sigma residual gyro scale-factor error (the spec's `gyro_scale`), dimensionless.
    sigma_scale: f64,
    stations: Vec<ContinuousStation>,
    last: Option<ContinuousStation>,
    /// Inclination and toolface while standing at the frontier, rad.
    rest_at_frontier: Option<(f64, f64)>,
    /// (t, A, I1) per point, for the closure's look-up of the integrated azimuth.
    trace: Vec<(f64, f64, f64)>,
    /// A mid-run station's restart, applied at the first point after its end.
    restart: Option<Restart>,
    /// The rows of the mid-run point stations (true: with the station's own azimuth),
    /// merged into `stations` at the end.
    point_rows: Vec<(ContinuousStation, bool)>,
}

/// What a mid-run point station restarts the integration with (module doc).
///
/// # Units
/// Seconds; radians; `sigma_dw_rps` rad/s, `sigma_dw1_rps_per_s` rad/s^2.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Restart {
    /// The station's end: the run after it uses the new estimates.
    t_end_s: f64,
    /// Time of position 1, the new drift's origin.
    t1_s: f64,
    /// The station's azimuth and its sigma, when it has one.
    azimuth: Option<(f64, f64)>,
    sigma_dw_rps: f64,
    sigma_dw1_rps_per_s: f64,
}

/// The streaming continuous-mode processor.
#[derive(Debug, Clone)]
pub struct ContinuousProcessor {
    site: Site,
    opts: ContinuousOptions,
    finder: StationFinder,
    ring: VecDeque<Sample>,
    first_md: Option<f64>,
    correction: Option<Correction>,
    point_stations: Vec<(StationPositions, StationSolution)>,
    accel_bias: Vector3<f64>,
    acc: BlockAcc,
    block_t0: f64,
    block_k: f64,
    last_t: Option<f64>,
    gap_pending: bool,
    window: VecDeque<Block>,
    /// Index in `window` of the next block to smooth.
    center: usize,
    integ: Option<Integrator>,
    samples: u64,
    error: Option<ContinuousError>,
}

impl ContinuousProcessor {
    /// A processor for a run at `site`. Options that are not finite and positive
    /// (`step_m`, `block_s`, `gap_s`, `ring_s`) make [`ContinuousProcessor::finish`] fail.
    pub fn new(site: Site, mut opts: ContinuousOptions) -> Self {
        opts.finder = finder_options(&opts);
        let error = [
            ("step_m", opts.step_m),
            ("block_s", opts.block_s),
            ("gap_s", opts.gap_s),
            ("ring_s", opts.ring_s),
        ]
        .into_iter()
        .find(|(_, v)| !(v.is_finite() && *v > 0.0))
        .map(|(what, _)| ContinuousError::Options(what));
        ContinuousProcessor {
            site,
            finder: StationFinder::new(opts.finder.clone()),
            opts,
            ring: VecDeque::new(),
            first_md: None,
            correction: None,
            point_stations: Vec::new(),
            accel_bias: Vector3::zeros(),
            acc: BlockAcc::default(),
            block_t0: f64::NAN,
            block_k: 0.0,
            last_t: None,
            gap_pending: true,
            window: VecDeque::new(),
            center: 0,
            integ: None,
            samples: 0,
            error,
        }
    }

    /// Takes one raw (uncalibrated) sample; samples must come in time order.
    pub fn push(&mut self, raw: &Sample) {
        if self.error.is_some() {
            return;
        }
        self.samples += 1;
        let mut s = *raw;
        self.opts.calibration.apply(&mut s);
        if let Some(st) = self.finder.push(&s) {
            self.on_point_station(st);
        }
        if self.correction.is_none() {
            self.align(s);
        } else {
            self.run_sample(s);
        }
    }

    /// Ends the run and returns the stations.
    pub fn finish(mut self) -> Result<ContinuousResult, ContinuousError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let finder = std::mem::replace(&mut self.finder, StationFinder::new(self.opts.finder.clone()));
        if let Some(st) = finder.finish() {
            self.on_point_station(st);
        }
        if self.correction.is_none() && self.error.is_none() {
            // The log ended while aligning: without a station, replay everything.
            self.start_without_station();
        }
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if self.samples == 0 {
            return Err(ContinuousError::NoSamples);
        }
        self.close_block();
        self.flush_window();
        let mut integ = self.integ.take().ok_or(ContinuousError::NoRun)?;
        integ.finish();
        let tol = self.opts.finder.depth_tol_m;
        let rows = std::mem::take(&mut integ.point_rows);
        // Rows without an azimuth of their own carry the integrated one: the closure corrects
        // them like the grid rows; the others are the stations' own answers.
        let (own, integrated): (Vec<_>, Vec<_>) = rows.into_iter().partition(|r| r.1);
        integ.merge_rows(integrated.into_iter().map(|r| r.0), tol);
        let mut closures = Vec::new();
        if self.opts.closure {
            closures = integ.apply_closure(self.point_stations.iter().skip(1).map(|(p, s)| (p, s)));
        }
        integ.merge_rows(own.into_iter().map(|r| r.0), tol);
        if integ.stations.len() < 2 {
            return Err(ContinuousError::NoRun);
        }
        // The first station is the start station: its inclination comes from the five
        // positions at rest, not from the frame slewing to its holding angle.
        if let (Some(first), Some(sol)) = (integ.stations.first_mut(), self.point_stations.first().map(|p| &p.1)) {
            if let (Some(inc), Some(sig), true) = (
                sol.inclination_rad,
                sol.sigma_inclination_rad,
                (sol.md_m - first.md_m).abs() < self.opts.finder.depth_tol_m,
            ) {
                first.inclination_rad = inc;
                first.sigma_inclination_rad = sig;
                first.flags.push(Flag::PointStation);
                first.flags.sort();
            }
        }
        let (point_positions, point_stations) = self.point_stations.into_iter().unzip();
        Ok(ContinuousResult {
            stations: integ.stations,
            point_stations,
            point_positions,
            closures,
            accel_bias_mps2: self.accel_bias,
            samples: self.samples,
        })
    }

    fn on_point_station(&mut self, st: StationPositions) {
        let mut positions = st.clone();
        if self.correction.is_some() && self.opts.station_accel_bias {
            for p in &mut positions.positions {
                p.accel_mps2 -= self.accel_bias;
            }
        }
        let sol = solve_station(&positions, &self.site, &self.opts.compass);
        let first = self.point_stations.is_empty() && self.correction.is_none();
        self.point_stations.push((positions, sol.clone()));
        if first {
            self.start_from_station(&st, &sol);
        } else if self.integ.is_some() {
            self.mid_run_station(&st, &sol);
        }
    }

    /// A point station after the start (module doc, "Mid-run point stations"): its row, and
    /// without the closure the restart from its compassing.
    fn mid_run_station(&mut self, st: &StationPositions, sol: &StationSolution) {
        let t1 = st.positions.first().map_or(0.0, |p| p.t_s);
        let t_end = station_end_s(st);
        let (sigma_dw, sigma_dw1) = self.station_sigmas(st);
        let restart = Restart {
            t_end_s: t_end,
            t1_s: t1,
            azimuth: sol.azimuth_rad.zip(sol.sigma_azimuth_rad),
            sigma_dw_rps: sigma_dw,
            sigma_dw1_rps_per_s: sigma_dw1,
        };
        // An incomplete station (a position missing) gives no bias and drift to trust.
        let no_restart = self.opts.closure || !st.is_complete();
        if let (false, Some(old), Some(bias)) = (no_restart, self.correction, sol.bias_rps) {
            let new = Correction {
                bias_rps: bias,
                drift_rps_per_s: sol.drift_rps_per_s.unwrap_or(0.0),
                t1_s: t1,
                ..old
            };
            // Samples after the station already went through the old correction: the
            // corrections are linear in t, so a block's mean takes the difference at its
            // mean time.
            let delta = |t: f64| old.gyro_rps(t) - new.gyro_rps(t);
            for b in self.window.iter_mut().filter(|b| b.t_s > t_end) {
                b.gyro_rps += delta(b.t_s);
            }
            if self.acc.n > 0 {
                let n = f64::from(self.acc.n);
                self.acc.gyro += n * delta(self.acc.t / n);
            }
            self.correction = Some(new);
        }
        if let Some(integ) = self.integ.as_mut() {
            integ.point_row(st, sol, self.opts.closure);
            if !no_restart {
                integ.restart = Some(restart);
                if integ.prev.is_some_and(|p| p.t_s >= t_end) {
                    integ.apply_restart();
                }
            }
        }
    }

    /// The predicted 1-sigma bias and drift-rate errors of a station's estimates (rad/s,
    /// rad/s^2): bias from the five positions about s/sqrt(2), drift (w02 - w01)/(4 tau).
    fn station_sigmas(&self, st: &StationPositions) -> (f64, f64) {
        let spec = &self.opts.compass.spec;
        let tau = st
            .positions
            .first()
            .and_then(|p| p.duration_s)
            .unwrap_or(self.opts.compass.default_tau_s);
        let s_pos = spec.gyro_position_sigma_rps(tau);
        let sigma_dw = (s_pos / 2f64.sqrt()).hypot(self.opts.residual_drift_rps);
        (sigma_dw, 2f64.sqrt() * s_pos / (4.0 * tau))
    }

    fn align(&mut self, s: Sample) {
        let md = s.depth_m.unwrap_or(0.0);
        let first = *self.first_md.get_or_insert(md);
        self.ring.push_back(s);
        while self.ring.front().is_some_and(|f| s.t_s - f.t_s > self.opts.ring_s) {
            self.ring.pop_front();
        }
        if (md - first).abs() > self.opts.align_move_m {
            self.start_without_station();
        }
    }

    fn start_without_station(&mut self) {
        let Some(a0) = self.opts.initial_azimuth_rad else {
            self.error = Some(ContinuousError::NoStartStation);
            return;
        };
        let t1 = self.ring.front().map_or(0.0, |s| s.t_s);
        self.correction = Some(Correction {
            bias_rps: 0.0,
            drift_rps_per_s: 0.0,
            t1_s: t1,
            accel_bias_mps2: Vector3::zeros(),
        });
        let spec = &self.opts.compass.spec;
        // No station: the bias is whatever calibration left, at the spec's 1 sigma.
        let sigma_dw = spec.gyro_bias_rps.abs().hypot(self.opts.residual_drift_rps);
        self.integ = Some(self.integrator(a0, t1, 0.0, sigma_dw, spec.gyro_drift_rps_per_s));
        let ring = std::mem::take(&mut self.ring);
        for s in ring {
            self.run_sample(s);
        }
    }

    fn start_from_station(&mut self, st: &StationPositions, sol: &StationSolution) {
        let a0 = match (self.opts.initial_azimuth_rad, sol.azimuth_rad) {
            (Some(a), _) | (None, Some(a)) => a,
            (None, None) => {
                self.error = Some(ContinuousError::StartUnsolved {
                    md_m: st.md_m,
                    why: sol.note.clone().unwrap_or_else(|| "vertical station".into()),
                });
                return;
            }
        };
        let t1 = st.positions.first().map_or(0.0, |p| p.t_s);
        let t_end = station_end_s(st);
        // The carousel: the true specific force turns with the frame, so the mean over
        // the four directions (1 and 5 share one) is the x, y bias.
        if self.opts.station_accel_bias && st.is_complete() {
            let p = &st.positions;
            let m =
                (0.5 * (p[0].accel_mps2 + p[4].accel_mps2) + p[1].accel_mps2 + p[2].accel_mps2 + p[3].accel_mps2) / 4.0;
            self.accel_bias = Vector3::new(m.x, m.y, 0.0);
        }
        self.correction = Some(Correction {
            bias_rps: sol.bias_rps.unwrap_or(0.0),
            drift_rps_per_s: sol.drift_rps_per_s.unwrap_or(0.0),
            t1_s: t1,
            accel_bias_mps2: self.accel_bias,
        });
        let (sigma_dw, sigma_dw1) = self.station_sigmas(st);
        let sigma0 = if self.opts.initial_azimuth_rad.is_some() {
            0.0
        } else {
            sol.sigma_azimuth_rad.unwrap_or(0.0)
        };
        self.integ = Some(self.integrator(a0, t1, sigma0, sigma_dw, sigma_dw1));
        let ring = std::mem::take(&mut self.ring);
        for s in ring.into_iter().filter(|s| s.t_s > t_end) {
            self.run_sample(s);
        }
    }

    fn integrator(&self, a0: f64, t1: f64, sigma0: f64, sigma_dw: f64, sigma_dw1: f64) -> Integrator {
        let spec = &self.opts.compass.spec;
        let g = self.site.gravity_mps2;
        let window_s = self.opts.block_s * (2 * self.opts.smooth_half_blocks + 1) as f64;
        let sigma_inc = (spec.accel_bias_mps2 / g).hypot(spec.accel_noise_mps2_rhz / (g * window_s.sqrt()));
        Integrator {
            site: self.site,
            prev: None,
            azimuth_rad: a0,
            dads: 0.0,
            i1: 0.0,
            i2: 0.0,
            t1_s: t1,
            flags: Vec::new(),
            dir: 0.0,
            md0: 0.0,
            frontier: 0.0,
            next_grid: 0.0,
            sigma0,
            sigma_dw,
            sigma_dw1,
            sigma_inc,
            sigma_accel_xy: if self.opts.station_accel_bias {
                // What the carousel's mean leaves: the white noise of four positions.
                spec.accel_position_sigma_mps2(self.opts.compass.default_tau_s * 4.0)
            } else {
                spec.accel_bias_mps2
            },
            sigma_accel_z: spec.accel_bias_mps2,
            i_acc: 0.0,
            i_scale: 0.0,
            sigma_scale: spec.gyro_scale,
            stations: Vec::new(),
            last: None,
            rest_at_frontier: None,
            trace: Vec::new(),
            restart: None,
            point_rows: Vec::new(),
        }
    }

    fn run_sample(&mut self, mut s: Sample) {
        if let Some(c) = &self.correction {
            c.apply(&mut s);
        }
        if let Some(last) = self.last_t {
            if s.t_s - last > self.opts.gap_s {
                self.close_block();
                self.flush_window();
                self.gap_pending = true;
            }
        }
        self.last_t = Some(s.t_s);
        // Blocks on a fixed time grid from the run's first sample (a block's sample count
        // then never jitters with the rounding of t).
        if self.block_t0.is_nan() {
            self.block_t0 = s.t_s;
        }
        let k = ((s.t_s - self.block_t0) / self.opts.block_s + 1e-6).floor();
        if k != self.block_k {
            self.close_block();
            self.block_k = k;
        }
        let a = &mut self.acc;
        a.n += 1;
        a.t += s.t_s;
        a.md += s.depth_m.unwrap_or(0.0);
        a.gyro += s.gyro_rps;
        a.accel += s.accel_mps2;
    }

    fn close_block(&mut self) {
        let a = std::mem::take(&mut self.acc);
        if a.n == 0 {
            return;
        }
        let n = f64::from(a.n);
        self.window.push_back(Block {
            t_s: a.t / n,
            md_m: a.md / n,
            gyro_rps: a.gyro / n,
            accel_mps2: a.accel / n,
            after_gap: std::mem::take(&mut self.gap_pending),
        });
        let k = self.opts.smooth_half_blocks + ACCEL_HALF_BLOCKS;
        while self.center + k < self.window.len() {
            self.smooth_center();
        }
    }

    /// Smooths the window's centre block, hands it to the integrator, drops what no later
    /// fit needs.
    fn smooth_center(&mut self) {
        let k = self.opts.smooth_half_blocks;
        let c = self.center;
        let lo = c.saturating_sub(k);
        let hi = (c + k).min(self.window.len().saturating_sub(1));
        let Some(&b) = self.window.get(c) else {
            return;
        };
        let mut fit = LineFit::default();
        for j in lo..=hi {
            if let Some(w) = self.window.get(j) {
                let n = self.kinematic_free(j);
                let (theta, _) = crate::core::frames::inclination_toolface(&n);
                fit.add(w.t_s - b.t_s, n, theta);
            }
        }
        let (mut n, theta_rate) = fit.solve();
        // The centripetal acceleration of the curved path, v^2 dt/ds = v theta' e_high +
        // v A' stheta e_right, with e_high = (spsi, cpsi, 0) and e_right = (cpsi, -spsi, 0)
        // in F: about 1e-4 g at 1 m/s in 1 deg/10 m, as large as an accelerometer bias.
        let (theta0, psi0) = crate::core::frames::inclination_toolface(&n);
        let v = self.speed_at(c);
        let a_rate = self.integ.as_ref().map_or(0.0, |i| i.dads) * v;
        let (sp, cp) = psi0.sin_cos();
        let (hi_side, right) = (v * theta_rate, v * a_rate * theta0.sin());
        n -= Vector3::new(hi_side * sp + right * cp, hi_side * cp - right * sp, 0.0);
        let (theta, psi) = crate::core::frames::inclination_toolface(&n);
        let p = Point {
            t_s: b.t_s,
            md_m: b.md_m,
            theta,
            psi,
            theta_rate,
            gyro_rps: b.gyro_rps,
            after_gap: b.after_gap,
        };
        if let Some(integ) = self.integ.as_mut() {
            integ.step(p, &self.opts);
        }
        self.center += 1;
        while self.center > k + ACCEL_HALF_BLOCKS {
            self.window.pop_front();
            self.center -= 1;
        }
    }

    /// The depth rate at block `j` from its neighbours, m/s.
    fn speed_at(&self, j: usize) -> f64 {
        let (a, b) = (self.window.get(j.saturating_sub(1)), self.window.get(j + 1));
        match (a, b) {
            (Some(a), Some(b)) if b.t_s > a.t_s => (b.md_m - a.md_m) / (b.t_s - a.t_s),
            _ => 0.0,
        }
    }

    /// Block `j`'s specific force with the winch's acceleration along the hole put back
    /// (it reads on z, down-hole being -z), the acceleration from a second difference of
    /// the depth over +-[`ACCEL_HALF_BLOCKS`] (narrow, so a ramp's start smears little;
    /// wide enough that the depth's rounding stays below the accelerometer noise).
    fn kinematic_free(&self, j: usize) -> Vector3<f64> {
        let Some(b) = self.window.get(j) else {
            return Vector3::zeros();
        };
        let mut n = b.accel_mps2;
        let m = ACCEL_HALF_BLOCKS.min(j).min(self.window.len().saturating_sub(1) - j);
        if let (true, Some(a), Some(z)) = (m > 0, self.window.get(j - m), self.window.get(j + m)) {
            let (h1, h2) = (b.t_s - a.t_s, z.t_s - b.t_s);
            if h1 > 0.0 && h2 > 0.0 {
                n.z += 2.0 * ((z.md_m - b.md_m) / h2 - (b.md_m - a.md_m) / h1) / (h1 + h2);
            }
        }
        n
    }

    /// Smooths every block left (a gap or the end: the fits become one-sided).
    fn flush_window(&mut self) {
        while self.center < self.window.len() {
            self.smooth_center();
        }
        self.window.clear();
        self.center = 0;
    }
}

/// Least-squares straight lines through the specific force (value at x = 0) and theta
/// (slope), x the time from the centre block.
#[derive(Debug, Clone, Copy, Default)]
struct LineFit {
    n: f64,
    sx: f64,
    sxx: f64,
    sv: Vector3<f64>,
    sxv: Vector3<f64>,
    sy: f64,
    sxy: f64,
}

impl LineFit {
    fn add(&mut self, x: f64, v: Vector3<f64>, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sxx += x * x;
        self.sv += v;
        self.sxv += x * v;
        self.sy += y;
        self.sxy += x * y;
    }

    /// The fitted vector at x = 0 and the slope of y (0 when there is a single point).
    fn solve(&self) -> (Vector3<f64>, f64) {
        let d = self.n * self.sxx - self.sx * self.sx;
        if self.n < 2.0 || d <= 1e-12 * self.sxx.max(1e-300) {
            return (self.sv / self.n.max(1.0), 0.0);
        }
        let slope_v = (self.n * self.sxv - self.sx * self.sv) / d;
        let value = (self.sv - slope_v * self.sx) / self.n;
        let slope_y = (self.n * self.sxy - self.sx * self.sy) / d;
        (value, slope_y)
    }
}

/// The signals the azimuth rate depends on at one instant.
///
/// # Units
/// `theta_rad` inclination [0, pi] and `psi_rad` toolface of the gyro frame (from the
/// accelerometers), `theta_rate_rps` d(theta)/dt, `wx_rps` the gyro (on x) with its bias
/// removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Signals {
    pub theta_rad: f64,
    pub psi_rad: f64,
    pub theta_rate_rps: f64,
    pub wx_rps: f64,
}

/// The azimuth rate of docs/METHOD.md section 5 (eq. 16, gyro on x):
/// `A' = [theta' cpsi + Omega sphi stheta spsi - Omega cphi (sA cpsi - cA ctheta spsi) - wx] / (stheta spsi)`.
/// The caller keeps `stheta spsi` away from 0 (the module doc's degenerate sections).
///
/// # Units
/// `a_rad` azimuth clockwise from north; rad/s out.
pub fn azimuth_rate(site: &Site, a_rad: f64, s: &Signals) -> f64 {
    let (st, ct) = s.theta_rad.sin_cos();
    let (sp, cp) = s.psi_rad.sin_cos();
    let (sa, ca) = a_rad.sin_cos();
    let om = crate::core::earth::EARTH_RATE_RPS;
    let (sphi, cphi) = site.latitude_rad.sin_cos();
    (s.theta_rate_rps * cp + om * sphi * st * sp - om * cphi * (sa * cp - ca * ct * sp) - s.wx_rps) / (st * sp)
}

impl Integrator {
    fn flag(&mut self, f: Flag) {
        if !self.flags.contains(&f) {
            self.flags.push(f);
        }
    }

    fn step(&mut self, p: Point, opts: &ContinuousOptions) {
        let (min_st, min_sp) = (opts.min_inclination_rad.sin(), opts.min_sin_psi);
        let (rev_tol, step_m) = (opts.reversal_tol_m, opts.step_m);
        let Some(q) = self.prev else {
            // The run's first point: the first station, at the start station's azimuth.
            self.md0 = p.md_m;
            self.frontier = p.md_m;
            self.prev = Some(p);
            self.emit(p.md_m, p.t_s, p.theta, p.psi);
            self.trace.push((p.t_s, self.azimuth_rad, self.i1));
            return;
        };
        if self.restart.is_some_and(|r| p.t_s >= r.t_end_s) {
            self.apply_restart();
        }
        let h = p.t_s - q.t_s;
        let dmd = p.md_m - q.md_m;
        let a_before = self.azimuth_rad;
        let sp_mid = (0.5 * (p.psi.sin() + q.psi.sin())).abs();
        let st_mid = (0.5 * (p.theta + q.theta)).sin();
        if p.after_gap {
            self.flag(Flag::Gap);
            self.azimuth_rad += self.dads * dmd;
        } else if dmd.abs() < REST_SPEED_MPS * h {
            // At rest: the azimuth of the hole at the probe holds (whatever the frame does).
        } else if st_mid < min_st || p.theta.sin() < min_st || q.theta.sin() < min_st {
            self.flag(Flag::NearVertical);
            // The hole's azimuth may change while it is held, by nothing the gyro sees: no
            // sigma bounds it from here until a station re-anchors it.
            self.sigma0 = f64::INFINITY;
        } else if sp_mid < min_sp || p.psi.sin().abs() < min_sp || q.psi.sin().abs() < min_sp {
            // At rest (a station's turns, the frame slewing before the run) the bridge is
            // exact: nothing to flag.
            if dmd.abs() > 1e-3 {
                self.flag(Flag::FrameOffApsidal);
            }
            self.azimuth_rad += self.dads * dmd;
        } else {
            let mid = Point {
                t_s: q.t_s + 0.5 * h,
                md_m: 0.5 * (q.md_m + p.md_m),
                theta: 0.5 * (q.theta + p.theta),
                psi: q.psi + 0.5 * wrap_pi(p.psi - q.psi),
                theta_rate: 0.5 * (q.theta_rate + p.theta_rate),
                gyro_rps: 0.5 * (q.gyro_rps + p.gyro_rps),
                after_gap: false,
            };
            let f = |a: f64, s: &Point| {
                let sig = Signals {
                    theta_rad: s.theta,
                    psi_rad: s.psi,
                    theta_rate_rps: s.theta_rate,
                    wx_rps: s.gyro_rps,
                };
                azimuth_rate(&self.site, a, &sig)
            };
            let a = self.azimuth_rad;
            let k1 = f(a, &q);
            let k2 = f(a + 0.5 * h * k1, &mid);
            let k3 = f(a + 0.5 * h * k2, &mid);
            let k4 = f(a + h * k3, &p);
            self.azimuth_rad = a + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            self.i_acc += h * self.accel_sensitivity(a, &mid);
            let w = 1.0 / (st_mid * sp_mid);
            self.i_scale += h * mid.gyro_rps * w;
            self.i1 += h * w;
            self.i2 += h * w * (mid.t_s - self.t1_s).abs();
            // dA/ds for the bridges, only from real motion.
            if dmd.abs() > 0.05 * h {
                self.dads = (self.azimuth_rad - a_before) / dmd;
            }
        }
        self.prev = Some(p);
        self.trace.push((p.t_s, self.azimuth_rad, self.i1));
        // Direction and depth stations.
        if self.dir == 0.0 {
            if (p.md_m - self.md0).abs() > rev_tol {
                self.dir = (p.md_m - self.md0).signum();
                self.next_grid = if self.dir > 0.0 {
                    ((self.md0 / step_m).floor() + 1.0) * step_m
                } else {
                    ((self.md0 / step_m).ceil() - 1.0) * step_m
                };
            } else {
                return;
            }
        }
        if (self.frontier - p.md_m) * self.dir > rev_tol {
            self.flag(Flag::DepthReversal);
        }
        while (p.md_m - self.next_grid) * self.dir >= 0.0 && (self.next_grid - q.md_m) * self.dir > 0.0 {
            let u = ((self.next_grid - q.md_m) / dmd).clamp(0.0, 1.0);
            let az = a_before + u * (self.azimuth_rad - a_before);
            let saved = self.azimuth_rad;
            self.azimuth_rad = az;
            let md = self.next_grid;
            self.emit(
                md,
                q.t_s + u * h,
                q.theta + u * (p.theta - q.theta),
                q.psi + u * wrap_pi(p.psi - q.psi),
            );
            self.azimuth_rad = saved;
            self.next_grid += self.dir * step_m;
        }
        if (p.md_m - self.frontier) * self.dir > 0.0 {
            self.frontier = p.md_m;
            self.last = Some(self.station(p.md_m, p.t_s, p.theta, p.psi));
            self.rest_at_frontier = None;
        } else if dmd.abs() < REST_SPEED_MPS * h && (p.md_m - self.frontier).abs() < 0.01 {
            // Standing at the deepest point so far: the accelerometers at rest (no winch
            // acceleration smeared into them) give the last station's inclination.
            self.rest_at_frontier = Some((p.theta, p.psi));
        }
    }

    /// |dA'/dpsi| sigma_psi + |dA'/dtheta| sigma_theta at one point, rad/s: the rate error
    /// the accelerometer biases cause through the toolface and inclination errors
    /// (docs/METHOD.md section 6: `dpsi = dn_xpsi / (g stheta)`, `dtheta = (dn_ypsi ctheta - dn_z stheta) / g`).
    fn accel_sensitivity(&self, a_rad: f64, p: &Point) -> f64 {
        let g = self.site.gravity_mps2;
        let (st, ct) = p.theta.sin_cos();
        let sigma_psi = self.sigma_accel_xy / (g * st.max(1e-3));
        let sigma_theta = (self.sigma_accel_xy * ct).hypot(self.sigma_accel_z * st) / g;
        let eps = 1e-6;
        let rate = |theta: f64, psi: f64| {
            let sig = Signals {
                theta_rad: theta,
                psi_rad: psi,
                theta_rate_rps: p.theta_rate,
                wx_rps: p.gyro_rps,
            };
            azimuth_rate(&self.site, a_rad, &sig)
        };
        let d_psi = (rate(p.theta, p.psi + eps) - rate(p.theta, p.psi - eps)) / (2.0 * eps);
        let d_theta = (rate(p.theta + eps, p.psi) - rate(p.theta - eps, p.psi)) / (2.0 * eps);
        d_psi.abs() * sigma_psi + d_theta.abs() * sigma_theta
    }

    /// The predicted 1-sigma azimuth error reached (docs/METHOD.md eqs. 18-20), rad.
    fn sigma_azimuth(&self) -> f64 {
        self.sigma0
            .hypot(self.sigma_dw * self.i1)
            .hypot(self.sigma_dw1 * self.i2)
            .hypot(self.i_acc)
            .hypot(self.sigma_scale * self.i_scale)
    }

    /// Restarts the azimuth and its sigma from a mid-run station (module doc).
    fn apply_restart(&mut self) {
        let Some(r) = self.restart.take() else {
            return;
        };
        self.sigma0 = match r.azimuth {
            Some((a, sigma)) => {
                // Unwrapped, continuous with the trace.
                self.azimuth_rad += wrap_pi(a - self.azimuth_rad);
                sigma
            }
            None => self.sigma_azimuth(),
        };
        (self.i1, self.i2, self.i_acc, self.i_scale) = (0.0, 0.0, 0.0, 0.0);
        self.t1_s = r.t1_s;
        self.sigma_dw = r.sigma_dw_rps;
        self.sigma_dw1 = r.sigma_dw1_rps_per_s;
    }

    /// Records a mid-run point station's row: its own answers where it has them, else the
    /// integration's state (the probe stands at the station: nothing has changed since).
    /// A row with its own azimuth is marked so (the closure leaves it alone). With the
    /// closure the azimuth stays the integrated one: the closure's conditional mean at the
    /// anchor combines it with the station's (module doc).
    fn point_row(&mut self, st: &StationPositions, sol: &StationSolution, closure: bool) {
        let t1 = st.positions.first().map_or(0.0, |p| p.t_s);
        let (theta, psi) = self.prev.map_or((0.0, 0.0), |p| (p.theta, p.psi));
        let mut row = self.station(sol.md_m, t1, sol.inclination_rad.unwrap_or(theta), psi);
        row.flags = vec![Flag::PointStation];
        if let Some(sig) = sol.sigma_inclination_rad.filter(|_| sol.inclination_rad.is_some()) {
            row.sigma_inclination_rad = sig;
        }
        if let Some(tf) = sol.toolface_rad {
            row.toolface_rad = tf;
        }
        if let (Some(a), Some(sig), false) = (sol.azimuth_rad, sol.sigma_azimuth_rad, closure) {
            row.azimuth_rad = wrap_2pi(a);
            row.sigma_azimuth_rad = sig;
            self.point_rows.push((row, true));
            return;
        }
        if sol.azimuth_rad.is_none() && sol.inclination_rad.is_some() && st.is_complete() {
            // A solved station without an azimuth is too close to vertical.
            row.flags.push(Flag::NearVertical);
        }
        self.point_rows.push((row, false));
    }

    /// Puts point-station rows among the stations in the run's order; a row within `tol_m`
    /// of one already there replaces it and takes its flags.
    fn merge_rows(&mut self, rows: impl Iterator<Item = ContinuousStation>, tol_m: f64) {
        let dir = if self.dir == 0.0 { 1.0 } else { self.dir };
        for mut row in rows {
            for s in self.stations.iter().filter(|s| (s.md_m - row.md_m).abs() < tol_m) {
                row.flags.extend(s.flags.iter().copied());
            }
            row.flags.sort();
            row.flags.dedup();
            self.stations.retain(|s| (s.md_m - row.md_m).abs() >= tol_m);
            let k = self.stations.partition_point(|s| (s.md_m - row.md_m) * dir < 0.0);
            self.stations.insert(k, row);
        }
    }

    fn station(&self, md_m: f64, t_s: f64, theta: f64, psi: f64) -> ContinuousStation {
        let sa = self.sigma_azimuth();
        let mut flags = self.flags.clone();
        flags.sort();
        ContinuousStation {
            md_m,
            t_s,
            inclination_rad: theta,
            azimuth_rad: wrap_2pi(self.azimuth_rad),
            toolface_rad: wrap_2pi(psi),
            sigma_azimuth_rad: sa,
            sigma_inclination_rad: self.sigma_inc,
            flags,
            i1_s: self.i1,
        }
    }

    fn emit(&mut self, md_m: f64, t_s: f64, theta: f64, psi: f64) {
        let s = self.station(md_m, t_s, theta, psi);
        self.flags.clear();
        self.stations.push(s);
    }

    /// Writes the last depth reached as a station unless a grid station sits there.
    fn finish(&mut self) {
        if let Some((theta, psi)) = self.rest_at_frontier {
            let frontier = self.frontier;
            for s in self.last.iter_mut().chain(self.stations.last_mut()) {
                if (s.md_m - frontier).abs() < 0.01 {
                    s.inclination_rad = theta;
                    s.toolface_rad = wrap_2pi(psi);
                }
            }
        }
        if let Some(mut last) = self.last.take() {
            let done = self.stations.last().is_some_and(|s| (s.md_m - last.md_m).abs() < 1e-3);
            if !done {
                for f in self.flags.drain(..) {
                    if !last.flags.contains(&f) {
                        last.flags.push(f);
                    }
                }
                last.flags.sort();
                self.stations.push(last);
            }
        }
    }

    /// The integrated azimuth (unwrapped) and I1 at `t_s`, from the trace.
    fn at_time(&self, t_s: f64) -> Option<(f64, f64)> {
        let k = self.trace.partition_point(|e| e.0 <= t_s);
        let e = self.trace.get(k.saturating_sub(1))?;
        Some((e.1, e.2))
    }

    /// The closure of the module doc, at every anchor station after the run's start.
    fn apply_closure<'a>(
        &mut self,
        anchors: impl Iterator<Item = (&'a StationPositions, &'a StationSolution)>,
    ) -> Vec<Closure> {
        let q = self.sigma_dw * self.sigma_dw;
        // Knots: (I1, the error estimate there, its posterior sigma, the mismatch's gain
        // terms of the stretch that ends there); the run's start first.
        let mut knots: Vec<Knot> = vec![Knot {
            i1: 0.0,
            error: 0.0,
            sigma: self.sigma0,
            delta: 0.0,
            var_delta: 1.0,
        }];
        let mut out = Vec::new();
        for (st, sol) in anchors {
            let (Some(a_st), Some(t1)) = (sol.azimuth_rad, st.positions.first().map(|p| p.t_s)) else {
                continue;
            };
            let Some((a_int, i1)) = self.at_time(t1) else {
                continue;
            };
            let Some(&prev) = knots.last() else {
                continue;
            };
            if i1 <= prev.i1 {
                continue;
            }
            // e(t) = e_prev + u (I1 - I1_prev), u = -dw; the mismatch sees it plus the
            // anchor's own error: delta = e(I1_b) - eps_b.
            let di = i1 - prev.i1;
            let delta = wrap_pi(a_int - a_st) - prev.error;
            let sigma_b = sol.sigma_azimuth_rad.unwrap_or(0.0);
            let var_e = prev.sigma * prev.sigma + q * di * di;
            let var_delta = var_e + sigma_b * sigma_b;
            let gain = if var_delta > 0.0 { var_e / var_delta } else { 1.0 };
            out.push(Closure {
                md_m: sol.md_m,
                mismatch_rad: wrap_pi(a_int - a_st),
                drift_rps: if var_delta > 0.0 && q > 0.0 {
                    -q * di * delta / var_delta
                } else {
                    -delta / di
                },
            });
            knots.push(Knot {
                i1,
                error: prev.error + gain * delta,
                sigma: (var_e - var_e * gain).max(0.0).sqrt(),
                delta,
                var_delta,
            });
        }
        if knots.len() < 2 {
            return out;
        }
        for s in &mut self.stations {
            let k = knots.partition_point(|k| k.i1 <= s.i1_s);
            let (corr, sigma) = match (knots.get(k.wrapping_sub(1)), knots.get(k)) {
                (Some(a), Some(b)) => {
                    // E[e(t) | delta] = Cov(e(t), delta) / Var(delta) delta.
                    let (dt, db) = (s.i1_s - a.i1, b.i1 - a.i1);
                    let var_t = a.sigma * a.sigma + q * dt * dt;
                    let cov = a.sigma * a.sigma + q * dt * db;
                    let g = if b.var_delta > 0.0 { cov / b.var_delta } else { dt / db };
                    let post = (var_t - cov * cov / b.var_delta.max(f64::MIN_POSITIVE)).max(0.0);
                    (a.error + g * b.delta, post.sqrt())
                }
                (Some(a), None) => (a.error, a.sigma.hypot(q.sqrt() * (s.i1_s - a.i1))),
                _ => (0.0, s.sigma_azimuth_rad),
            };
            s.azimuth_rad = wrap_2pi(s.azimuth_rad - corr);
            // The closure's model is the drift's; an azimuth held through a near-vertical
            // section stays unbounded.
            if s.sigma_azimuth_rad.is_finite() {
                s.sigma_azimuth_rad = sigma;
            }
            if corr != 0.0 && !s.flags.contains(&Flag::Closure) {
                s.flags.push(Flag::Closure);
                s.flags.sort();
            }
        }
        out
    }
}

/// A closure anchor (see [`Integrator::apply_closure`]). Radians; `i1` in s.
#[derive(Debug, Clone, Copy)]
struct Knot {
    i1: f64,
    /// The azimuth error estimated at the anchor, and its posterior sigma.
    error: f64,
    sigma: f64,
    /// The stretch's mismatch (less the previous knot's error) and its variance.
    delta: f64,
    var_delta: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, depth_m: f64) -> Sample {
        Sample {
            t_s,
            depth_m: Some(depth_m),
            frame_rad: None,
            gyro_rps: 0.0,
            accel_mps2: Vector3::new(0.0, 0.0, 9.8),
            temp_c: None,
        }
    }

    #[test]
    fn bad_options_fail_instead_of_looping() {
        let site = Site::at_latitude(0.5);
        for opts in [
            ContinuousOptions {
                step_m: 0.0,
                ..Default::default()
            },
            ContinuousOptions {
                block_s: f64::NAN,
                ..Default::default()
            },
        ] {
            let mut p = ContinuousProcessor::new(
                site,
                ContinuousOptions {
                    initial_azimuth_rad: Some(0.0),
                    ..opts
                },
            );
            for i in 0..100 {
                p.push(&sample(f64::from(i), f64::from(i)));
            }
            assert!(matches!(p.finish(), Err(ContinuousError::Options(_))));
        }
    }

    #[test]
    fn no_samples_and_no_start_station_are_errors() {
        let site = Site::at_latitude(0.5);
        let p = ContinuousProcessor::new(site, ContinuousOptions::default());
        assert_eq!(p.finish(), Err(ContinuousError::NoStartStation));
        let mut p = ContinuousProcessor::new(site, ContinuousOptions::default());
        for i in 0..100 {
            p.push(&sample(f64::from(i), f64::from(i)));
        }
        assert_eq!(p.finish(), Err(ContinuousError::NoStartStation));
    }

    #[test]
    fn azimuth_rate_inverts_eq16() {
        // wx of docs/METHOD.md eq. 16 for a known A', back through the formula.
        let site = Site::at_latitude(61f64.to_radians());
        let om = crate::core::earth::EARTH_RATE_RPS;
        let (sphi, cphi) = site.latitude_rad.sin_cos();
        for (a, th, psi, thr, ar) in [(0.3, 0.4, 1.5, 1e-3, 2e-3), (4.0, 1.2, -1.7, -2e-4, -5e-3)] {
            let (sa, ca, st, ct, sp, cp) = (
                f64::sin(a),
                f64::cos(a),
                f64::sin(th),
                f64::cos(th),
                f64::sin(psi),
                f64::cos(psi),
            );
            let wx = thr * cp + (om * sphi - ar) * st * sp - om * cphi * (sa * cp - ca * ct * sp);
            let s = Signals {
                theta_rad: th,
                psi_rad: psi,
                theta_rate_rps: thr,
                wx_rps: wx,
            };
            assert!((azimuth_rate(&site, a, &s) - ar).abs() < 1e-15);
        }
    }
}
