//! The continuous-mode simulator (docs/METHOD.md section 5): a start station, then the probe
//! running along a [`WellProfile`] with the housing twisting and the frame motor holding
//! the gyro axis in the apsidal plane; optional mid-run and end stations.

use super::{PlanError, Sensors, StationTruth, SurveyErrors, NOMINAL_FRAME_RAD};
use super::{PointSurveyPlan, StationPlan, WellProfile};
use crate::core::earth::Site;
use crate::core::frames::{f_from_g, heading_of};
use crate::core::probe::{
    angular_rate_rps, draw_turn_on_bias, normal, path_specific_force_mps2, temperature_c, turn_duration_s, Attitude,
    AttitudeRates, RaisedCosineTurn, TravelProfile, TRAVEL_ACCEL_MPS2,
};
use crate::core::sample::Sample;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::units::{wrap_2pi, wrap_pi};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, TAU};

/// A continuous survey to simulate: a point station at the start, a run along
/// the profile at a steady speed with the housing twisting and the frame motor holding the
/// gyro axis in the apsidal plane, and optionally a point station at the end.
///
/// # Timeline
/// Start station at the run's first depth (settle, five positions as in point mode, the
/// housing at rest); then the frame motor takes over, the winch waits `lead_s` and runs to
/// the other end of the profile (accelerating at [`TRAVEL_ACCEL_MPS2`], cruising at
/// `speed_mps`); then, with `end_station`, a five-position station relative to the frame
/// angle the probe arrived with, else `lead_s` more at rest with the frame still held.
/// With `mid_stations_m`, the run stops at each of those depths (in the run's order): the
/// winch brakes to rest, a five-position station exactly like the start station follows
/// (same settle and timing, frame angles relative to the frame angle it arrived with),
/// then the frame motor takes over again, the winch waits `lead_s` and runs on.
///
/// # Housing and frame
/// While the probe moves, the housing turns about its axis at
/// `(twist_rate + r(t)) |v| / speed`, `r` a Gauss-Markov rate of sigma `twist_noise_rps`
/// and correlation time `twist_correlation_s` (cable twist: whole turns over a run). The
/// frame motor reads the toolface from the (simulated, erroneous) accelerometers of the
/// previous sample and turns the frame at `gain * wrap(psi_hold - psi_measured)`, limited
/// to `motor_max_rps`, so the holding error is the housing rate over the gain plus the
/// accelerometers' toolface error. The gyro axis x is in the apsidal plane at
/// `psi_hold = 90 deg` (sin psi = 1).
///
/// # Gyro drift
/// `dw(t) = dw0 + dw1 (t - t_mid1) + shift` with dw0, dw1 drawn as in point mode and `shift`
/// (from the run's start on) drawn once from `N(0, run_bias_shift_rps)`: the part of the
/// drift that the start station cannot see (the paper's "constant drift" of the run).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousPlan {
    pub profile: WellProfile,
    pub site: Site,
    pub spec: SensorSpec,
    pub acquisition: Acquisition,
    /// Running speed, m/s (> 0).
    pub speed_mps: f64,
    /// True: run into the hole (md increasing); false: out of it.
    pub into_hole: bool,
    pub settle_s: f64,
    pub rest_margin_s: f64,
    /// Time between the start station's end and the winch starting, s (the frame slews to
    /// its holding angle meanwhile).
    pub lead_s: f64,
    pub end_station: bool,
    /// Depths of point stations in the middle of the run, m (strictly inside the profile's
    /// range, distinct; any order).
    pub mid_stations_m: Vec<f64>,
    /// Housing toolface at the start, rad; None: drawn uniformly from the seed.
    pub housing_toolface_rad: Option<f64>,
    pub twist_rate_rps: f64,
    pub twist_noise_rps: f64,
    pub twist_correlation_s: f64,
    /// Frame control law: proportional gain, 1/s, and the motor's rate limit, rad/s.
    pub frame_gain_per_s: f64,
    pub motor_max_rps: f64,
    /// 1-sigma bias shift of the run (see the type doc), rad/s.
    pub run_bias_shift_rps: f64,
    pub seed: u64,
}

/// The toolface at which the gyro axis x lies in the apsidal plane on the high side, rad.
pub const PSI_HOLD_RAD: f64 = FRAC_PI_2;

impl ContinuousPlan {
    /// A plan at 1 m/s into the hole with the default sensor, a 100 Hz sample rate, one
    /// housing turn per 100 m (plus 1 deg/s of random rate), a frame gain of 5/s and a
    /// 60 deg/s motor, no run bias shift, no end station.
    pub fn new(profile: WellProfile, site: Site) -> Self {
        ContinuousPlan {
            profile,
            site,
            spec: SensorSpec::default(),
            acquisition: Acquisition::default(),
            speed_mps: 1.0,
            into_hole: true,
            settle_s: 10.0,
            rest_margin_s: 2.0,
            lead_s: 5.0,
            end_station: false,
            mid_stations_m: Vec::new(),
            housing_toolface_rad: None,
            twist_rate_rps: 3.6f64.to_radians(),
            twist_noise_rps: 1f64.to_radians(),
            twist_correlation_s: 30.0,
            frame_gain_per_s: 5.0,
            motor_max_rps: 60f64.to_radians(),
            run_bias_shift_rps: 0.0,
            seed: 0,
        }
    }

    /// Checks the numbers the point-mode checks cover plus the continuous ones.
    pub fn validate(&self) -> Result<(), PlanError> {
        let (a, b) = self.profile.md_range_m();
        let station = |md_m: f64| StationPlan {
            md_m,
            inclination_rad: self.profile.at(md_m).inclination_rad,
            azimuth_rad: 0.0,
            housing_toolface_rad: self.housing_toolface_rad,
        };
        let point = PointSurveyPlan {
            stations: vec![station(a), station(b)],
            site: self.site,
            spec: self.spec.clone(),
            acquisition: self.acquisition.clone(),
            travel_speed_mps: self.speed_mps,
            settle_s: self.settle_s,
            rest_margin_s: self.rest_margin_s,
            seed: self.seed,
        };
        point.validate()?;
        for (what, v) in [
            ("lead_s", self.lead_s),
            ("twist_noise_rps", self.twist_noise_rps),
            ("run_bias_shift_rps", self.run_bias_shift_rps),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PlanError(format!(
                    "{what} = {}: must be a finite number >= 0",
                    crate::error::Short(v)
                )));
            }
        }
        for (what, v) in [
            ("twist_correlation_s", self.twist_correlation_s),
            ("frame_gain_per_s", self.frame_gain_per_s),
            ("motor_max_rps", self.motor_max_rps),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlanError(format!(
                    "{what} = {}: must be a finite number > 0",
                    crate::error::Short(v)
                )));
            }
        }
        for (i, &md) in self.mid_stations_m.iter().enumerate() {
            let dup = self.mid_stations_m[..i].iter().any(|&o| (o - md).abs() < 1e-6);
            if !(md.is_finite() && md > a && md < b) || dup {
                return Err(PlanError(format!(
                    "mid-run station {} at md {md} m: must be a distinct depth strictly between {a} and {b} m",
                    i + 1
                )));
            }
        }
        if !self.twist_rate_rps.is_finite() {
            return Err(PlanError(format!(
                "twist_rate_rps = {}: must be finite",
                self.twist_rate_rps
            )));
        }
        Ok(())
    }
}

/// What the continuous simulator did: the answers a processor should find.
///
/// # Units
/// SI; times from the log's start. The hole's truth at any depth is `profile.at(md)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousTruth {
    pub start_station: StationTruth,
    pub end_station: Option<StationTruth>,
    /// The mid-run stations in the run's order (numbered from 2; the end station, if any,
    /// comes after them). Frame angles, housing toolface, toolface and heading are final once
    /// the stream has reached each station.
    pub mid_stations: Vec<StationTruth>,
    /// The winch starts (first leg) and stops (last leg), s.
    pub t_run_start_s: f64,
    pub t_run_end_s: f64,
    pub md_start_m: f64,
    pub md_end_m: f64,
    /// The drawn bias shift of the run, rad/s.
    pub run_bias_shift_rps: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// A point station: frame angles relative to `frame_ref_rad`, timeline of `truth`.
    Station(Which),
    /// Frame under the motor's control; the winch moves on its legs.
    Run,
}

/// Which point station of a continuous run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Which {
    Start,
    Mid(usize),
    End,
}

/// One move of the winch between two stops: it starts at `t0_s` from `md_from_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    t0_s: f64,
    md_from_m: f64,
    md_to_m: f64,
    travel: TravelProfile,
}

/// The streaming continuous-mode simulator: an iterator of [`Sample`]s (SI), constant memory.
#[derive(Debug, Clone)]
pub struct ContinuousSimulator {
    plan: ContinuousPlan,
    truth: ContinuousTruth,
    sensors: Sensors,
    legs: Vec<Leg>,
    /// dw0 and dw1 of the survey (one bias model, point-mode draws), rad/s and rad/s^2.
    dw0_rps: f64,
    dw1_rps_per_s: f64,
    next_index: u64,
    sample_count: u64,
    twist: ChaCha8Rng,
    twist_rps: f64,
    twist_phi: f64,
    housing_rad: f64,
    frame_rad: f64,
    /// The toolface the motor's controller measured at the previous sample, rad.
    psi_measured_rad: f64,
    /// The end station's frame angles are fixed (relative to the arrival's frame angle).
    end_frozen: bool,
    /// The toolface of the previous sample, rad (for the toolface rate).
    psi_prev_rad: Option<f64>,
    /// The same for each mid-run station.
    mid_frozen: Vec<bool>,
}

impl ContinuousSimulator {
    /// Lays out the timeline and draws the errors. An invalid plan (see
    /// [`ContinuousPlan::validate`]) gives an empty stream.
    pub fn new(plan: &ContinuousPlan) -> Self {
        let mut params = ChaCha8Rng::seed_from_u64(plan.seed);
        let mut twist = ChaCha8Rng::seed_from_u64(plan.seed);
        twist.set_stream(2);
        let spec = &plan.spec;
        let fs = plan.acquisition.sample_rate_hz;
        let sensors = Sensors::new(spec, fs, plan.seed, &mut params);
        let toolface_draw = params.gen_range(0.0..TAU);
        let frame_err: [[f64; 5]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| spec.frame_position_error_rad * normal(&mut params)));
        let (dw0, dw1) = draw_turn_on_bias(spec, &mut params);
        let shift = plan.run_bias_shift_rps * normal(&mut params);
        // Drawn after everything else, so a plan without mid-run stations keeps its draws.
        let mid_err: Vec<[f64; 5]> = plan
            .mid_stations_m
            .iter()
            .map(|_| std::array::from_fn(|_| spec.frame_position_error_rad * normal(&mut params)))
            .collect();

        let twist_phi = if fs > 0.0 && plan.twist_correlation_s > 0.0 {
            (-1.0 / (fs * plan.twist_correlation_s)).exp()
        } else {
            0.0
        };
        let twist_rps = plan.twist_noise_rps * normal(&mut twist);
        let valid = plan.validate().is_ok();
        let (lo, hi) = plan.profile.md_range_m();
        let (md_start_m, md_end_m) = if plan.into_hole { (lo, hi) } else { (hi, lo) };
        let housing = wrap_2pi(plan.housing_toolface_rad.unwrap_or(toolface_draw));
        let acq = &plan.acquisition;
        let station_at = |t0: f64, md_m: f64, frame_ref: f64, err: &[f64; 5], housing: f64| {
            let hold_s = acq.tau_s + plan.rest_margin_s;
            let mut windows = [(0.0, 0.0); 5];
            let mut tw = t0 + plan.settle_s;
            for (k, w) in windows.iter_mut().enumerate() {
                *w = (tw, tw + hold_s);
                tw += hold_s + if k < 4 { turn_s(acq, k) } else { 0.0 };
            }
            let p = plan.profile.at(md_m);
            let frames: [f64; 5] = std::array::from_fn(|k| frame_ref + NOMINAL_FRAME_RAD[k] + err[k]);
            let psi01 = housing + frames[0];
            let m = f_from_g(p.azimuth_rad, p.inclination_rad, psi01);
            StationTruth {
                station: 0,
                md_m,
                inclination_rad: p.inclination_rad,
                azimuth_rad: wrap_2pi(p.azimuth_rad),
                housing_toolface_rad: wrap_2pi(housing),
                toolface_rad: wrap_2pi(psi01),
                heading_rad: heading_of(&m.transpose()),
                gyro_bias_rps: 0.0,
                gyro_drift_rps_per_s: dw1,
                frame_angles_rad: frames,
                t_start_s: t0,
                t_end_s: windows[4].1,
                position_windows_s: windows,
            }
        };
        let mut start = station_at(0.0, md_start_m, 0.0, &frame_err[0], housing);
        start.station = 1;
        let t_mid1 = start.position_mid_s(0);
        start.gyro_bias_rps = dw0;
        let t_run_start_s = start.t_end_s + plan.lead_s;
        let sign = if plan.into_hole { 1.0 } else { -1.0 };
        let mut stops: Vec<(f64, [f64; 5])> = plan.mid_stations_m.iter().copied().zip(mid_err).collect();
        stops.sort_by(|a, b| (sign * a.0).total_cmp(&(sign * b.0)));
        let (mut legs, mut mids) = (Vec::new(), Vec::new());
        let (mut t0, mut from) = (t_run_start_s, md_start_m);
        for (to, err) in stops.iter().map(|(md, e)| (*md, Some(e))).chain([(md_end_m, None)]) {
            let travel = TravelProfile::new((to - from).abs(), plan.speed_mps, TRAVEL_ACCEL_MPS2);
            legs.push(Leg {
                t0_s: t0,
                md_from_m: from,
                md_to_m: to,
                travel,
            });
            if let Some(err) = err {
                let mut st = station_at(t0 + travel.duration_s(), to, 0.0, err, 0.0);
                st.station = mids.len() + 2;
                st.gyro_bias_rps = dw0 + dw1 * (st.position_mid_s(0) - t_mid1) + shift;
                t0 = st.t_end_s + plan.lead_s;
                mids.push(st);
            } else {
                t0 += travel.duration_s();
            }
            from = to;
        }
        let t_run_end_s = t0;
        let truth = ContinuousTruth {
            start_station: start.clone(),
            end_station: None,
            mid_stations: mids,
            t_run_start_s,
            t_run_end_s,
            md_start_m,
            md_end_m,
            run_bias_shift_rps: shift,
        };
        let mut sim = ContinuousSimulator {
            plan: plan.clone(),
            truth,
            sensors,
            legs,
            dw0_rps: dw0 - dw1 * t_mid1,
            dw1_rps_per_s: dw1,
            next_index: 0,
            sample_count: 0,
            twist,
            twist_rps,
            twist_phi,
            housing_rad: housing,
            frame_rad: start.frame_angles_rad[0],
            psi_measured_rad: housing + start.frame_angles_rad[0],
            end_frozen: false,
            psi_prev_rad: None,
            mid_frozen: vec![false; plan.mid_stations_m.len()],
        };
        if !valid {
            return sim;
        }
        let t_end = if plan.end_station {
            // The end station's frame angles are relative to wherever the frame arrives:
            // known only while streaming, so the truth holds the nominal layout (frame
            // angles relative to 0) until the run reaches it.
            let mut end = station_at(t_run_end_s, md_end_m, 0.0, &frame_err[1], 0.0);
            end.station = sim.truth.mid_stations.len() + 2;
            let t = end.t_end_s;
            sim.truth.end_station = Some(end);
            t
        } else {
            // The log runs on for `lead_s` with the probe at rest at the end.
            t_run_end_s + plan.lead_s
        };
        sim.sample_count = (t_end * fs).floor() as u64 + 1;
        sim
    }

    /// What the simulator drew and laid out. The end station's frame angles, housing
    /// toolface, toolface and heading are final once the stream has passed the run's end.
    pub fn truth(&self) -> &ContinuousTruth {
        &self.truth
    }

    pub fn errors(&self) -> &SurveyErrors {
        self.sensors.errors()
    }

    pub fn sample_count(&self) -> u64 {
        self.sample_count
    }

    /// The deterministic gyro bias at `t_s` (dw0 + dw1 t, plus the run's shift once the
    /// start station is over), rad/s.
    pub fn deterministic_bias_rps(&self, t_s: f64) -> f64 {
        let shift = if t_s >= self.truth.start_station.t_end_s {
            self.truth.run_bias_shift_rps
        } else {
            0.0
        };
        self.dw0_rps + self.dw1_rps_per_s * t_s + shift
    }

    /// Measured depth, its rate and acceleration at `t_s`.
    fn depth_at(&self, t_s: f64) -> (f64, f64, f64) {
        let sign = if self.plan.into_hole { 1.0 } else { -1.0 };
        let k = self.legs.partition_point(|l| l.t0_s <= t_s);
        let Some(leg) = k.checked_sub(1).and_then(|k| self.legs.get(k)) else {
            return (self.truth.md_start_m, 0.0, 0.0);
        };
        if t_s >= leg.t0_s + leg.travel.duration_s() {
            return (leg.md_to_m, 0.0, 0.0);
        }
        let (s, v, a) = leg.travel.at(t_s - leg.t0_s);
        (leg.md_from_m + sign * s, sign * v, sign * a)
    }

    fn phase(&self, t_s: f64) -> Phase {
        let tr = &self.truth;
        if t_s < tr.start_station.t_end_s {
            Phase::Station(Which::Start)
        } else if tr.end_station.is_some() && t_s >= tr.t_run_end_s {
            Phase::Station(Which::End)
        } else if let Some(k) = tr
            .mid_stations
            .iter()
            .position(|m| t_s >= m.t_start_s && t_s < m.t_end_s)
        {
            Phase::Station(Which::Mid(k))
        } else {
            Phase::Run
        }
    }

    /// The frame angle of a station at `t_s`: rests and raised-cosine turns between them.
    fn station_frame(st: &StationTruth, acq: &Acquisition, t_s: f64) -> f64 {
        let w = &st.position_windows_s;
        let f = &st.frame_angles_rad;
        if t_s < w[0].1 {
            return f[0];
        }
        for k in 0..4 {
            let (end, next) = (w[k].1, w[k + 1].0);
            if t_s < end {
                return f[k];
            }
            if t_s < next {
                let d = turn_s(acq, k);
                let u = if d > 0.0 {
                    ((t_s - end) / d).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let turn = RaisedCosineTurn {
                    delta_rad: f[k + 1] - f[k],
                    duration_s: d,
                };
                return f[k] + turn.angle_rad(u);
            }
        }
        f[4]
    }
}

/// Duration of the turn after position `k` (0-based) of a station, s.
fn turn_s(acq: &Acquisition, k: usize) -> f64 {
    turn_duration_s(NOMINAL_FRAME_RAD[k + 1] - NOMINAL_FRAME_RAD[k], acq.turn_time_s)
}

impl Iterator for ContinuousSimulator {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        if self.next_index >= self.sample_count {
            return None;
        }
        let fs = self.plan.acquisition.sample_rate_hz;
        let dt = 1.0 / fs;
        let t_s = self.next_index as f64 / fs;
        self.next_index += 1;
        let (md, md_rate, md_acc) = self.depth_at(t_s);
        let p = self.plan.profile.at(md);
        // The housing twists only while the probe moves (module doc of the plan).
        let moving = (md_rate / self.plan.speed_mps).abs();
        match self.phase(t_s) {
            Phase::Station(which) => {
                // Freeze a later station's frame reference at its first sample.
                let (st, frozen) = match which {
                    Which::Start => (None, None),
                    Which::Mid(k) => (self.truth.mid_stations.get_mut(k), self.mid_frozen.get_mut(k)),
                    Which::End => (self.truth.end_station.as_mut(), Some(&mut self.end_frozen)),
                };
                if let (Some(st), Some(frozen)) = (st, frozen) {
                    if !*frozen {
                        *frozen = true;
                        for f in st.frame_angles_rad.iter_mut() {
                            *f += self.frame_rad;
                        }
                        st.housing_toolface_rad = wrap_2pi(self.housing_rad);
                        let psi01 = self.housing_rad + st.frame_angles_rad[0];
                        st.toolface_rad = wrap_2pi(psi01);
                        let m = f_from_g(p.azimuth_rad, p.inclination_rad, psi01);
                        st.heading_rad = heading_of(&m.transpose());
                    }
                }
                let st = match which {
                    Which::Start => Some(&self.truth.start_station),
                    Which::Mid(k) => self.truth.mid_stations.get(k),
                    Which::End => self.truth.end_station.as_ref(),
                };
                if let Some(st) = st {
                    self.frame_rad = Self::station_frame(st, &self.plan.acquisition, t_s);
                }
            }
            Phase::Run => {
                let err = wrap_pi(PSI_HOLD_RAD - self.psi_measured_rad);
                let rate = (self.plan.frame_gain_per_s * err).clamp(-self.plan.motor_max_rps, self.plan.motor_max_rps);
                self.frame_rad += rate * dt;
                self.housing_rad += (self.plan.twist_rate_rps + self.twist_rps) * moving * dt;
            }
        }
        self.twist_rps = self.twist_phi * self.twist_rps
            + self.plan.twist_noise_rps
                * (1.0 - self.twist_phi * self.twist_phi).max(0.0).sqrt()
                * normal(&mut self.twist);
        let psi = self.housing_rad + self.frame_rad;
        let attitude = Attitude {
            azimuth_rad: p.azimuth_rad,
            inclination_rad: p.inclination_rad,
            toolface_rad: psi,
        };
        let m = attitude.m();
        let rates = AttitudeRates {
            azimuth_rps: p.azimuth_per_m * md_rate,
            inclination_rps: p.inclination_per_m * md_rate,
            // The toolface rate over the last step (the frame motor's and the housing's turns).
            toolface_rps: self.psi_prev_rad.map_or(0.0, |p| (psi - p) / dt),
        };
        self.psi_prev_rad = Some(psi);
        let w_true = angular_rate_rps(&attitude, &m, &self.plan.site.earth_rate_enu_rps(), &rates);
        // Specific force: gravity's reaction plus the acceleration of the curved path.
        let n_true = path_specific_force_mps2(
            &m,
            self.plan.site.gravity_mps2,
            p.inclination_rad,
            p.azimuth_rad,
            p.inclination_per_m,
            p.azimuth_per_m,
            md_rate,
            md_acc,
        );

        let bias = self.deterministic_bias_rps(t_s);
        let (gyro_rps, accel_mps2) = self.sensors.read(w_true, n_true, bias);
        // The controller sees the toolface the accelerometers give.
        self.psi_measured_rad = accel_mps2.x.atan2(accel_mps2.y);
        Some(Sample {
            t_s,
            depth_m: Some(md),
            frame_rad: Some(self.frame_rad),
            gyro_rps,
            accel_mps2,
            temp_c: Some(temperature_c(md)),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = usize::try_from(self.sample_count - self.next_index).unwrap_or(usize::MAX);
        (left, Some(left))
    }
}

impl ExactSizeIterator for ContinuousSimulator {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::simulate::perfect_sensor;

    const LAT_DEG: f64 = 61.2;

    #[test]
    fn mid_run_stations_stop_the_probe_for_five_positions() {
        let pts = [(100.0, 0.3, 1.0), (300.0, 0.4, 1.2)];
        let mut p = ContinuousPlan::new(
            WellProfile::new(&pts).expect("profile"),
            Site::at_latitude(LAT_DEG.to_radians()),
        );
        p.acquisition.sample_rate_hz = 10.0;
        p.spec = perfect_sensor();
        p.mid_stations_m = vec![250.0, 150.0];
        let mut sim = ContinuousSimulator::new(&p);
        let samples: Vec<Sample> = sim.by_ref().collect();
        let mids = sim.truth().mid_stations.clone();
        assert_eq!(
            mids.iter().map(|m| (m.md_m, m.station)).collect::<Vec<_>>(),
            [(150.0, 2), (250.0, 3)]
        );
        let start = sim.truth().start_station.clone();
        for m in &mids {
            // The start station's timing, shifted to the arrival.
            assert!((m.t_end_s - m.t_start_s - (start.t_end_s - start.t_start_s)).abs() < 1e-9);
            for (k, w) in m.position_windows_s.iter().enumerate() {
                for s in samples.iter().filter(|s| s.t_s >= w.0 && s.t_s < w.1) {
                    assert_eq!(s.depth_m, Some(m.md_m));
                    let f = s.frame_rad.expect("frame");
                    assert!(
                        (f - m.frame_angles_rad[k]).abs() < 1e-9,
                        "{f} vs {}",
                        m.frame_angles_rad[k]
                    );
                }
            }
        }
        // Depth never goes back and reaches the end; mid stations are between the legs.
        assert!(samples.windows(2).all(|w| w[1].depth_m >= w[0].depth_m));
        assert_eq!(samples.last().and_then(|s| s.depth_m), Some(300.0));
        p.mid_stations_m = vec![300.0];
        assert!(p.validate().is_err());
    }
}
