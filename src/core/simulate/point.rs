//! The point-mode simulator: a survey of point stations (docs/METHOD.md sections 1-4).
//!
//! # The survey timeline
//!
//! Per station k (stations visited in the plan's order):
//!
//! 1. **travel** from the previous station's depth (none before the first station: the
//!    log starts with the probe at rest there). The winch accelerates at
//!    [`TRAVEL_ACCEL_MPS2`] to `travel_speed_mps`, runs, and brakes as hard (a triangular
//!    profile for short moves). Inclination, azimuth, housing toolface and frame angle
//!    move linearly with depth (azimuth and toolface the short way round); the gyro sees
//!    the kinematic rate `theta' cos psi - A' sin theta sin psi` of docs/METHOD.md eq. 16 and
//!    the accelerometers the axial acceleration. That is exact for this interpolated
//!    path; the real path between stations is not known, so travel samples are
//!    approximate by nature (a station finder excludes them anyway). The centripetal
//!    acceleration of the curved path (`v^2 * curvature`, about 1e-3 m/s^2 at 1 m/s and
//!    3 deg/30 m) is left out.
//! 2. **settle** for `settle_s` at rest, the frame at its position-1 angle.
//! 3. **five positions**: the frame rests at nominal 0, 90, 180, 270 deg, then goes back
//!    to 0 by turning -270 deg (the frame angle is continuous, never wrapped). Each rest
//!    lasts `tau_s + rest_margin_s`: the margin lets a station finder drop a short
//!    settling time after each stop and still average a full `tau_s`. Turns take
//!    `turn_time_s` per 90 deg with a raised-cosine profile (zero rate at both ends);
//!    samples are logged during turns too.
//!
//! Samples are at `t = i / sample_rate_hz`, i = 0, 1, ... up to the end of the last
//! station's fifth position.
//!
//! # The sensors
//!
//! The probe model's ([`crate::core::probe`]): attitude `M = f_from_g(A, theta, psi)` with
//! the frame toolface `psi = housing_toolface + frame_angle` (a frame angle of +90 deg
//! turns the old y axis into the new x axis, `wx(psi + 90) = wy(psi)`); the gyro on the
//! frame's x axis reads `(1 + s_g) a . omega + bias(t) + k . n + GM(t) + white`, `omega`
//! the earth rate plus the kinematic rate of docs/METHOD.md eq. 16 (the rates of A, theta and
//! the toolface psi), the accelerometers `(1 + s) (I + E) n + b + white`
//! ([`crate::core::probe::sensors`] says what each term is). In point mode:
//!
//! - the constant errors (the gyro's misalignment `a` and scale factor `s_g`, the residual
//!   of the g-sensitivity `k`, the accelerometers' `E`, `s` and `b`) are drawn once per
//!   survey ([`SurveyErrors`]);
//! - `bias(t) = dw0 + dw1 (t - t_mid1)` within a station (docs/METHOD.md section 3), `t_mid1`
//!   the mid-time of position 1's rest, dw0 and dw1 drawn at every station's turn-on: `dw0`
//!   is the survey-constant bias `spec.gyro_bias_rps` (its sign as given) plus a variation
//!   of sigma `0.1 |gyro_bias|`, `dw1 ~ N(0, gyro_drift)`. During travel the bias moves
//!   linearly from the last station's end value to the next one's;
//! - GM (the bias instability) and the white noises are stepped at the fixed sample rate.
//! - Frame: each rest angle is nominal + `N(0, frame_position_error)`; the frame-angle
//!   sensor reads the actual angle plus its reading error `N(0, frame_angle_reading_error)`,
//!   drawn per stop (a turn, and the travel after a station, keep the error of the stop
//!   they leave).
//! - Temperature: the probe model's ([`temperature_c`]), informational; no sensor depends
//!   on it.
//!
//! The random streams are laid out in the [parent module](super).

use super::{PlanError, Sensors, StationTruth, SurveyErrors, NOMINAL_FRAME_RAD};
use crate::core::earth::Site;
use crate::core::frames::{f_from_g, heading_of};
use crate::core::probe::{
    axial_signals, draw_turn_on_bias, normal, temperature_c, turn_duration_s, Attitude, AttitudeRates,
    RaisedCosineTurn, TravelProfile, TRAVEL_ACCEL_MPS2,
};
use crate::core::sample::Sample;
use crate::core::sensor::{Acquisition, SensorSpec};
use crate::units::{wrap_2pi, wrap_pi};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// One station to simulate.
///
/// # Units
/// `md_m` metres; `inclination_rad` in [0, pi]; `azimuth_rad` clockwise from north (any
/// finite value); `housing_toolface_rad` the housing's toolface (psi of the frame at
/// frame angle 0), None to draw it uniformly in [0, 2 pi) from the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct StationPlan {
    pub md_m: f64,
    pub inclination_rad: f64,
    pub azimuth_rad: f64,
    pub housing_toolface_rad: Option<f64>,
}

/// A point survey to simulate: stations, site, sensor errors, timing, seed.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSurveyPlan {
    pub stations: Vec<StationPlan>,
    pub site: Site,
    pub spec: SensorSpec,
    pub acquisition: Acquisition,
    /// Cable speed between stations, m/s (> 0).
    pub travel_speed_mps: f64,
    /// Rest at a station before position 1 starts, s.
    pub settle_s: f64,
    /// Extra rest at every position beyond `acquisition.tau_s`, s (see the module doc).
    pub rest_margin_s: f64,
    pub seed: u64,
}

impl PointSurveyPlan {
    /// A plan with the default sensor ([`SensorSpec::default`]), timing
    /// ([`Acquisition::default`]), 1 m/s travel, 10 s settle, 2 s rest margin and seed 0.
    pub fn new(stations: Vec<StationPlan>, site: Site) -> Self {
        PointSurveyPlan {
            stations,
            site,
            spec: SensorSpec::default(),
            acquisition: Acquisition::default(),
            travel_speed_mps: 1.0,
            settle_s: 10.0,
            rest_margin_s: 2.0,
            seed: 0,
        }
    }

    /// Checks that every number is one the simulator can work with (finite, in range).
    /// The message names the field in SI.
    pub fn validate(&self) -> Result<(), PlanError> {
        let bad =
            |what: &str, v: f64, want: &str| Err(PlanError(format!("{what} = {}: {want}", crate::error::Short(v))));
        if self.stations.is_empty() {
            return Err(PlanError("no stations to simulate".into()));
        }
        for (i, s) in self.stations.iter().enumerate() {
            let n = i + 1;
            if !s.md_m.is_finite() {
                return bad(&format!("station {n} md_m"), s.md_m, "must be finite");
            }
            if !(0.0..=PI).contains(&s.inclination_rad) {
                return bad(
                    &format!("station {n} inclination_rad"),
                    s.inclination_rad,
                    "must be in [0, pi]",
                );
            }
            if !s.azimuth_rad.is_finite() {
                return bad(&format!("station {n} azimuth_rad"), s.azimuth_rad, "must be finite");
            }
            if let Some(t) = s.housing_toolface_rad.filter(|t| !t.is_finite()) {
                return bad(&format!("station {n} housing_toolface_rad"), t, "must be finite");
            }
        }
        let lat = self.site.latitude_rad;
        if !(-FRAC_PI_2..=FRAC_PI_2).contains(&lat) {
            return bad("latitude_rad", lat, "must be in [-pi/2, pi/2]");
        }
        let positive = [
            ("gravity_mps2", self.site.gravity_mps2),
            ("travel_speed_mps", self.travel_speed_mps),
            ("tau_s", self.acquisition.tau_s),
            ("sample_rate_hz", self.acquisition.sample_rate_hz),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(what, v, "must be a finite number > 0");
            }
        }
        let s = &self.spec;
        let non_negative = [
            ("settle_s", self.settle_s),
            ("rest_margin_s", self.rest_margin_s),
            ("turn_time_s", self.acquisition.turn_time_s),
            ("gyro_drift_rps_per_s", s.gyro_drift_rps_per_s),
            ("gyro_arw_rprs", s.gyro_arw_rprs),
            ("gyro_bias_instability_rps", s.gyro_bias_instability_rps),
            (
                "gyro_g_sensitivity_residual_rps_per_mps2",
                s.gyro_g_sensitivity_residual_rps_per_mps2,
            ),
            ("accel_bias_mps2", s.accel_bias_mps2),
            ("accel_scale", s.accel_scale),
            ("accel_noise_mps2_rhz", s.accel_noise_mps2_rhz),
            ("frame_position_error_rad", s.frame_position_error_rad),
            ("gyro_misalignment_rad", s.gyro_misalignment_rad),
            ("accel_misalignment_rad", s.accel_misalignment_rad),
            ("gyro_scale", s.gyro_scale),
            ("frame_angle_reading_error_rad", s.frame_angle_reading_error_rad),
        ];
        for (what, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(what, v, "must be a finite number >= 0");
            }
        }
        if !s.gyro_bias_rps.is_finite() {
            return bad("gyro_bias_rps", s.gyro_bias_rps, "must be finite");
        }
        if let Some(k) = s.gyro_g_sensitivity_rps_per_mps2.iter().find(|k| !k.is_finite()) {
            return bad("gyro_g_sensitivity_rps_per_mps2", *k, "must be finite");
        }
        Ok(())
    }
}

/// A probe pose along the timeline. Angles in rad (see [`StationTruth`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pose {
    md_m: f64,
    inclination_rad: f64,
    azimuth_rad: f64,
    housing_toolface_rad: f64,
    frame_rad: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    Rest,
    /// Every coordinate moves by `delta` in proportion to the distance covered.
    Travel {
        delta: Pose,
        profile: TravelProfile,
    },
    /// The frame turns by `delta_rad` with a raised-cosine profile.
    Turn {
        delta_rad: f64,
    },
}

/// Where the probe is and how it moves at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Kinematics {
    pose: Pose,
    /// A', theta' and psi' (housing plus frame): the kinematic rates of eq. 16.
    rates: AttitudeRates,
    /// d^2(md)/dt^2, m/s^2 (positive: speeding up down-hole).
    md_accel_mps2: f64,
}

/// One piece of the timeline, `[t0_s, t1_s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    t0_s: f64,
    t1_s: f64,
    from: Pose,
    motion: Motion,
    /// The deterministic gyro bias is linear within a segment: value at t0 and slope.
    bias_t0_rps: f64,
    bias_slope_rps_per_s: f64,
    /// What the frame-angle sensor adds to the true frame angle in this segment, rad.
    frame_reading_error_rad: f64,
}

impl Segment {
    fn fraction(&self, t_s: f64) -> f64 {
        let d = self.t1_s - self.t0_s;
        if d > 0.0 {
            ((t_s - self.t0_s) / d).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// The pose and its rates at `t_s`.
    fn at(&self, t_s: f64) -> Kinematics {
        let u = self.fraction(t_s);
        let p = self.from;
        let still = |pose| Kinematics {
            pose,
            rates: AttitudeRates::default(),
            md_accel_mps2: 0.0,
        };
        match self.motion {
            Motion::Rest => still(p),
            Motion::Travel { delta: d, profile } => {
                // A segment exists only for a move of nonzero length (`push`).
                let (s, v, a) = profile.at(t_s - self.t0_s);
                let u = s / profile.distance_m();
                let du = v / profile.distance_m();
                let pose = Pose {
                    md_m: p.md_m + u * d.md_m,
                    inclination_rad: p.inclination_rad + u * d.inclination_rad,
                    azimuth_rad: p.azimuth_rad + u * d.azimuth_rad,
                    housing_toolface_rad: p.housing_toolface_rad + u * d.housing_toolface_rad,
                    frame_rad: p.frame_rad + u * d.frame_rad,
                };
                Kinematics {
                    pose,
                    rates: AttitudeRates {
                        azimuth_rps: d.azimuth_rad * du,
                        inclination_rps: d.inclination_rad * du,
                        toolface_rps: (d.housing_toolface_rad + d.frame_rad) * du,
                    },
                    md_accel_mps2: a * d.md_m.signum(),
                }
            }
            Motion::Turn { delta_rad } => {
                // `fraction` is 1 for an instant turn, whose rate is 0.
                let turn = RaisedCosineTurn {
                    delta_rad,
                    duration_s: self.t1_s - self.t0_s,
                };
                Kinematics {
                    rates: AttitudeRates {
                        toolface_rps: turn.rate_rps(u),
                        ..AttitudeRates::default()
                    },
                    ..still(Pose {
                        frame_rad: p.frame_rad + turn.angle_rad(u),
                        ..p
                    })
                }
            }
        }
    }
}

/// The streaming point-mode simulator: an iterator of [`Sample`]s (SI) in time order.
/// Memory is proportional to the number of stations, not samples; the same plan gives
/// the same samples bit for bit.
#[derive(Debug, Clone)]
pub struct PointSimulator {
    truth: Vec<StationTruth>,
    sensors: Sensors,
    segments: Vec<Segment>,
    segment: usize,
    site: Site,
    sample_rate_hz: f64,
    next_index: u64,
    sample_count: u64,
    /// The frame-angle sensor's reading error of the segments being laid out, rad.
    frame_reading_error_rad: f64,
}

impl PointSimulator {
    /// Lays out the timeline and draws the survey's and stations' errors.
    ///
    /// The plan should pass [`PointSurveyPlan::validate`]; an invalid plan gives an empty
    /// stream and no truth (never a panic or an endless stream).
    pub fn new(plan: &PointSurveyPlan) -> Self {
        let mut params = ChaCha8Rng::seed_from_u64(plan.seed);
        let fs = plan.acquisition.sample_rate_hz;
        let sensors = Sensors::new(&plan.spec, fs, plan.seed, &mut params);
        let mut sim = PointSimulator {
            truth: Vec::new(),
            sensors,
            segments: Vec::new(),
            segment: 0,
            site: plan.site,
            sample_rate_hz: fs,
            next_index: 0,
            sample_count: 0,
            frame_reading_error_rad: 0.0,
        };
        if plan.validate().is_err() {
            return sim;
        }
        sim.lay_out(plan, &mut params);
        let t_end = sim.segments.last().map_or(0.0, |s| s.t1_s);
        sim.sample_count = (t_end * fs).floor() as u64 + 1;
        sim
    }

    /// Builds the segments and the truth of every station.
    fn lay_out(&mut self, plan: &PointSurveyPlan, params: &mut ChaCha8Rng) {
        let spec = &plan.spec;
        let acq = &plan.acquisition;
        let hold_s = acq.tau_s + plan.rest_margin_s;
        let mut t = 0.0;
        // Where the probe is and what its bias is at the end of the previous station.
        let mut last: Option<(Pose, f64)> = None;
        // The frame-angle sensor's reading errors come from a stream of their own (as the
        // misalignments do), so that everything else is drawn as before they existed.
        let mut readings = ChaCha8Rng::seed_from_u64(plan.seed);
        readings.set_stream(4);
        for (i, st) in plan.stations.iter().enumerate() {
            let reading_err: [f64; 5] =
                std::array::from_fn(|_| spec.frame_angle_reading_error_rad * normal(&mut readings));
            // Draw everything, used or not, so the streams stay aligned (`simulate`'s module doc).
            let toolface_draw = params.gen_range(0.0..TAU);
            let frame_err: [f64; 5] = std::array::from_fn(|_| spec.frame_position_error_rad * normal(params));
            let (dw0, dw1) = draw_turn_on_bias(spec, params);

            let housing = wrap_2pi(st.housing_toolface_rad.unwrap_or(toolface_draw));
            let frames: [f64; 5] = std::array::from_fn(|k| NOMINAL_FRAME_RAD[k] + frame_err[k]);
            let at_station = Pose {
                md_m: st.md_m,
                inclination_rad: st.inclination_rad,
                azimuth_rad: wrap_2pi(st.azimuth_rad),
                housing_toolface_rad: housing,
                frame_rad: frames[0],
            };
            // The timeline of the station, then its bias model dw0 + dw1 (t - t_mid1).
            let profile = last.map(|(from, _)| {
                TravelProfile::new((st.md_m - from.md_m).abs(), plan.travel_speed_mps, TRAVEL_ACCEL_MPS2)
            });
            let t_arrive = t + profile.map_or(0.0, |p| p.duration_s());
            let mut windows = [(0.0, 0.0); 5];
            let mut turns = [(0.0, 0.0); 4];
            let mut tw = t_arrive + plan.settle_s;
            for k in 0..5 {
                windows[k] = (tw, tw + hold_s);
                tw += hold_s;
                if k < 4 {
                    let turn_s = turn_duration_s(NOMINAL_FRAME_RAD[k + 1] - NOMINAL_FRAME_RAD[k], acq.turn_time_s);
                    turns[k] = (tw, tw + turn_s);
                    tw += turn_s;
                }
            }
            let t_mid1 = 0.5 * (windows[0].0 + windows[0].1);
            let bias_at = |time: f64| dw0 + dw1 * (time - t_mid1);

            if let (Some((from, bias_from)), Some(profile)) = (last, profile) {
                let delta = Pose {
                    md_m: at_station.md_m - from.md_m,
                    inclination_rad: at_station.inclination_rad - from.inclination_rad,
                    azimuth_rad: wrap_pi(at_station.azimuth_rad - from.azimuth_rad),
                    housing_toolface_rad: wrap_pi(at_station.housing_toolface_rad - from.housing_toolface_rad),
                    frame_rad: at_station.frame_rad - from.frame_rad,
                };
                let dt = t_arrive - t;
                let slope = if dt > 0.0 {
                    (bias_at(t_arrive) - bias_from) / dt
                } else {
                    0.0
                };
                self.push(t, t_arrive, from, Motion::Travel { delta, profile }, bias_from, slope);
            }
            let rest = |sim: &mut Self, t0: f64, t1: f64, frame_rad: f64| {
                let pose = Pose {
                    frame_rad,
                    ..at_station
                };
                sim.push(t0, t1, pose, Motion::Rest, bias_at(t0), dw1);
            };
            self.frame_reading_error_rad = reading_err[0];
            rest(self, t_arrive, windows[0].0, frames[0]);
            for k in 0..5 {
                // Each stop is read with its own error; a turn keeps the error of its start.
                self.frame_reading_error_rad = reading_err[k];
                rest(self, windows[k].0, windows[k].1, frames[k]);
                if k < 4 {
                    let (t0, t1) = turns[k];
                    let pose = Pose {
                        frame_rad: frames[k],
                        ..at_station
                    };
                    let turn = Motion::Turn {
                        delta_rad: frames[k + 1] - frames[k],
                    };
                    self.push(t0, t1, pose, turn, bias_at(t0), dw1);
                }
            }
            t = windows[4].1;

            let psi01 = housing + frames[0];
            let m = f_from_g(at_station.azimuth_rad, st.inclination_rad, psi01);
            self.truth.push(StationTruth {
                station: i + 1,
                md_m: st.md_m,
                inclination_rad: st.inclination_rad,
                azimuth_rad: at_station.azimuth_rad,
                housing_toolface_rad: housing,
                toolface_rad: wrap_2pi(psi01),
                heading_rad: heading_of(&m.transpose()),
                gyro_bias_rps: dw0,
                gyro_drift_rps_per_s: dw1,
                frame_angles_rad: frames,
                t_start_s: t_arrive,
                t_end_s: t,
                position_windows_s: windows,
            });
            last = Some((
                Pose {
                    frame_rad: frames[4],
                    ..at_station
                },
                bias_at(t),
            ));
        }
    }

    fn push(&mut self, t0_s: f64, t1_s: f64, from: Pose, motion: Motion, bias_t0_rps: f64, slope: f64) {
        // Empty pieces (zero travel, zero settle, instant turns) carry no samples.
        if t1_s > t0_s {
            self.segments.push(Segment {
                t0_s,
                t1_s,
                from,
                motion,
                bias_t0_rps,
                bias_slope_rps_per_s: slope,
                frame_reading_error_rad: self.frame_reading_error_rad,
            });
        }
    }

    /// The truth of every station, in plan order.
    pub fn truth(&self) -> &[StationTruth] {
        &self.truth
    }

    /// The survey-constant errors drawn from the seed.
    pub fn errors(&self) -> &SurveyErrors {
        self.sensors.errors()
    }

    /// Total number of samples the stream yields.
    pub fn sample_count(&self) -> u64 {
        self.sample_count
    }

    /// Time of the last sample's segment end, s (the log's span).
    pub fn duration_s(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t1_s)
    }

    /// The error-free signals at `t_s` in segment `seg`: the true angular rate in F (earth
    /// rate and kinematic rate, rad/s), true specific force in F (m/s^2), and the pose.
    fn signals(&self, seg: &Segment, t_s: f64) -> (Vector3<f64>, Vector3<f64>, Pose) {
        let k = seg.at(t_s);
        let pose = k.pose;
        let attitude = Attitude {
            azimuth_rad: pose.azimuth_rad,
            inclination_rad: pose.inclination_rad,
            toolface_rad: pose.housing_toolface_rad + pose.frame_rad,
        };
        // The specific force: gravity's reaction and the acceleration along the hole.
        let (omega, n) = axial_signals(&self.site, &attitude, &k.rates, k.md_accel_mps2);
        (omega, n, pose)
    }
}

impl Iterator for PointSimulator {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        if self.next_index >= self.sample_count {
            return None;
        }
        let t_s = self.next_index as f64 / self.sample_rate_hz;
        self.next_index += 1;
        while self.segment + 1 < self.segments.len() && t_s >= self.segments[self.segment].t1_s {
            self.segment += 1;
        }
        let seg = *self.segments.get(self.segment)?;
        let (w_true, n_true, pose) = self.signals(&seg, t_s);
        let bias = seg.bias_t0_rps + seg.bias_slope_rps_per_s * (t_s - seg.t0_s);
        let (gyro_rps, accel_mps2) = self.sensors.read(w_true, n_true, bias);
        Some(Sample {
            t_s,
            depth_m: Some(pose.md_m),
            frame_rad: Some(pose.frame_rad + seg.frame_reading_error_rad),
            gyro_rps,
            accel_mps2,
            temp_c: Some(temperature_c(pose.md_m)),
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = usize::try_from(self.sample_count - self.next_index).unwrap_or(usize::MAX);
        (left, Some(left))
    }
}

impl ExactSizeIterator for PointSimulator {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::earth::EARTH_RATE_RPS;
    use crate::core::simulate::{perfect_sensor, BIAS_STATION_VARIATION};
    use crate::units::{dph_to_rps, dprh_to_rprs, g_to_mps2};
    use nalgebra::Matrix3;

    const LAT_DEG: f64 = 61.2;

    fn station(md_m: f64, inc_deg: f64, azi_deg: f64, tf_deg: Option<f64>) -> StationPlan {
        StationPlan {
            md_m,
            inclination_rad: inc_deg.to_radians(),
            azimuth_rad: azi_deg.to_radians(),
            housing_toolface_rad: tf_deg.map(f64::to_radians),
        }
    }

    /// A short survey: vertical, slightly tilted, inclined in every quadrant.
    fn plan(spec: SensorSpec, fs: f64, tau_s: f64) -> PointSurveyPlan {
        let stations = vec![
            station(100.0, 0.0, 0.0, Some(30.0)),
            station(130.0, 0.5, 75.0, None),
            station(160.0, 10.0, 135.0, Some(200.0)),
            station(190.0, 35.0, 250.0, None),
            station(190.0, 80.0, 340.0, Some(-45.0)),
        ];
        PointSurveyPlan {
            spec,
            acquisition: Acquisition {
                tau_s,
                turn_time_s: 3.0,
                sample_rate_hz: fs,
            },
            travel_speed_mps: 2.0,
            settle_s: 4.0,
            rest_margin_s: 1.0,
            seed: 7,
            ..PointSurveyPlan::new(stations, Site::at_latitude(LAT_DEG.to_radians()))
        }
    }

    /// docs/METHOD.md section 2, sign-corrected eq. 1, x row, written out (not via `f_from_g`).
    fn wx_eq1(a: f64, theta: f64, psi: f64) -> f64 {
        let (sa, ca) = a.sin_cos();
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = psi.sin_cos();
        let (sf, cf) = LAT_DEG.to_radians().sin_cos();
        EARTH_RATE_RPS * sf * st * sp - EARTH_RATE_RPS * cf * (sa * cp - ca * ct * sp)
    }

    /// The truth and all samples of a plan.
    fn run(p: &PointSurveyPlan) -> (Vec<StationTruth>, Vec<Sample>) {
        let sim = PointSimulator::new(p);
        (sim.truth().to_vec(), sim.collect())
    }

    fn in_window(s: &Sample, w: (f64, f64)) -> bool {
        s.t_s >= w.0 && s.t_s < w.1
    }

    /// Means of gyro and accelerometers over each position window of each station.
    fn position_means(samples: &[Sample], truth: &[StationTruth]) -> Vec<[(f64, Vector3<f64>); 5]> {
        truth
            .iter()
            .map(|tr| {
                std::array::from_fn(|k| {
                    let inside: Vec<&Sample> = samples
                        .iter()
                        .filter(|s| in_window(s, tr.position_windows_s[k]))
                        .collect();
                    let n = inside.len() as f64;
                    let g = inside.iter().map(|s| s.gyro_rps).sum::<f64>() / n;
                    let a = inside.iter().map(|s| s.accel_mps2).sum::<Vector3<f64>>() / n;
                    (g, a)
                })
            })
            .collect()
    }

    fn std_dev(x: impl Iterator<Item = f64> + Clone) -> f64 {
        let n = x.clone().count() as f64;
        let mean = x.clone().sum::<f64>() / n;
        (x.map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    }

    #[test]
    fn deterministic_for_a_seed() {
        let p = plan(SensorSpec::default(), 10.0, 5.0);
        let a: Vec<Sample> = PointSimulator::new(&p).collect();
        let b: Vec<Sample> = PointSimulator::new(&p).collect();
        assert_eq!(a, b);
        assert_eq!(PointSimulator::new(&p).truth(), PointSimulator::new(&p).truth());
        let other: Vec<Sample> = PointSimulator::new(&PointSurveyPlan { seed: 8, ..p.clone() }).collect();
        assert_eq!(a.len(), other.len());
        assert_ne!(a, other);
    }

    #[test]
    fn error_free_means_match_eq1_and_accelerometer_angles() {
        let p = plan(perfect_sensor(), 10.0, 5.0);
        let (truth, samples) = run(&p);
        let g = p.site.gravity_mps2;
        for (tr, means) in truth.iter().zip(position_means(&samples, &truth)) {
            for (k, (w, n)) in means.iter().enumerate() {
                let psi = tr.housing_toolface_rad + NOMINAL_FRAME_RAD[k];
                let want = wx_eq1(tr.azimuth_rad, tr.inclination_rad, psi);
                assert!(
                    (w - want).abs() < 1e-18,
                    "station {} pos {}: {w} vs {want}",
                    tr.station,
                    k + 1
                );
                // Eq. 1: n = g (s theta s psi, s theta c psi, c theta).
                assert!((n.norm() - g).abs() < 1e-12);
                let theta = n.x.hypot(n.y).atan2(n.z);
                assert!((theta - tr.inclination_rad).abs() < 1e-12, "station {}", tr.station);
                if tr.inclination_rad > 0.0 {
                    assert!(wrap_pi(n.x.atan2(n.y) - psi).abs() < 1e-9, "station {}", tr.station);
                }
            }
            // The quarter turn: position 2 reads wy at psi01 (docs/METHOD.md section 2).
            assert!((means[1].0 + means[3].0).abs() < 1e-18 && (means[0].0 + means[2].0).abs() < 1e-18);
        }
    }

    #[test]
    fn truth_toolface_and_heading_are_consistent() {
        let p = plan(perfect_sensor(), 10.0, 5.0);
        let (truth, samples) = run(&p);
        let phi = p.site.latitude_rad;
        let g = p.site.gravity_mps2;
        for (tr, means) in truth.iter().zip(position_means(&samples, &truth)) {
            let (wx1, n) = means[0];
            let wx2 = means[1].0;
            if tr.inclination_rad > 0.0 {
                assert!(wrap_pi(n.x.atan2(n.y) - tr.toolface_rad).abs() < 1e-9);
            }
            if tr.inclination_rad < 0.01 {
                // docs/METHOD.md eq. 13 (small mu, nu): the heading from the two earth-rate components.
                let h = (wx1 * g - n.x * EARTH_RATE_RPS * phi.sin()).atan2(wx2 * g - n.y * EARTH_RATE_RPS * phi.sin());
                assert!(wrap_pi(h - tr.heading_rad).abs() < 2e-4, "station {}", tr.station);
            }
            if tr.inclination_rad == 0.0 {
                // Vertical: M is a turn about the vertical by psi - A.
                assert!(wrap_pi(tr.toolface_rad - tr.azimuth_rad - tr.heading_rad).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn timeline_matches_the_plan() {
        let spec = SensorSpec {
            frame_position_error_rad: 0.2f64.to_radians(),
            ..perfect_sensor()
        };
        let p = plan(spec, 20.0, 6.0);
        let sim = PointSimulator::new(&p);
        let truth = sim.truth().to_vec();
        let count = sim.sample_count();
        let samples: Vec<Sample> = sim.collect();
        assert_eq!(samples.len() as u64, count);
        let fs = p.acquisition.sample_rate_hz;
        for (i, s) in samples.iter().enumerate() {
            assert_eq!(s.t_s, i as f64 / fs);
        }
        assert_eq!(truth[0].t_start_s, 0.0);
        let hold = p.acquisition.tau_s + p.rest_margin_s;
        let turn = p.acquisition.turn_time_s;
        for (i, tr) in truth.iter().enumerate() {
            assert_eq!(tr.md_m, p.stations[i].md_m);
            assert!((tr.position_windows_s[0].0 - tr.t_start_s - p.settle_s).abs() < 1e-9);
            for k in 0..5 {
                let (a, b) = tr.position_windows_s[k];
                assert!((b - a - hold).abs() < 1e-9);
                if k < 4 {
                    let gap = tr.position_windows_s[k + 1].0 - b;
                    let want = if k == 3 { 3.0 * turn } else { turn };
                    assert!((gap - want).abs() < 1e-9, "turn {k}: {gap}");
                }
                let nominal = [0.0, 90.0, 180.0, 270.0, 0.0][k];
                assert!((tr.frame_angles_rad[k].to_degrees() - nominal).abs() < 1.0);
                let rest: Vec<&Sample> = samples.iter().filter(|s| in_window(s, (a, b))).collect();
                assert!((rest.len() as f64 - hold * fs).abs() <= 1.0);
                assert!(rest.iter().all(|s| s.frame_rad == Some(tr.frame_angles_rad[k])));
                assert!(rest.iter().all(|s| s.depth_m == Some(tr.md_m)));
            }
            assert_eq!(tr.t_end_s, tr.position_windows_s[4].1);
            if i > 0 {
                // Accelerate at a to v, cruise, brake: d / v + v / a (or 2 sqrt(d / a) when short).
                let (d, v, a) = (
                    (tr.md_m - truth[i - 1].md_m).abs(),
                    p.travel_speed_mps,
                    TRAVEL_ACCEL_MPS2,
                );
                let travel = if d >= v * v / a {
                    d / v + v / a
                } else {
                    2.0 * (d / a).sqrt()
                };
                assert!(
                    (tr.t_start_s - truth[i - 1].t_end_s - travel).abs() < 1e-9,
                    "station {}",
                    i + 1
                );
            }
        }
        // The frame angle is continuous (never wrapped) and moves monotonically in each turn.
        for w in samples.windows(2) {
            let (a, b) = (w[0].frame_rad.unwrap_or(0.0), w[1].frame_rad.unwrap_or(0.0));
            assert!(
                (b - a).abs() < FRAC_PI_2 / (turn * fs) * 2.0,
                "jump at t = {}",
                w[1].t_s
            );
        }
        let last = truth.last().map_or(0.0, |t| t.t_end_s);
        assert!(samples.last().is_some_and(|s| s.t_s <= last && s.t_s > last - 1.0 / fs));
    }

    #[test]
    fn noise_statistics_match_the_spec() {
        let spec = SensorSpec {
            gyro_arw_rprs: dprh_to_rprs(0.05),
            accel_noise_mps2_rhz: g_to_mps2(2e-5),
            ..perfect_sensor()
        };
        let fs = 50.0;
        let noisy: Vec<Sample> = PointSimulator::new(&plan(spec.clone(), fs, 40.0)).collect();
        let clean: Vec<Sample> = PointSimulator::new(&plan(perfect_sensor(), fs, 40.0)).collect();
        assert_eq!(noisy.len(), clean.len());
        let gyro = noisy.iter().zip(&clean).map(|(a, b)| a.gyro_rps - b.gyro_rps);
        let want = spec.gyro_arw_rprs * fs.sqrt();
        let got = std_dev(gyro.clone());
        assert!((got / want - 1.0).abs() < 0.03, "gyro sigma {got} vs {want}");
        assert!((gyro.sum::<f64>() / noisy.len() as f64).abs() < 4.0 * want / (noisy.len() as f64).sqrt());
        for axis in 0..3 {
            let acc = noisy
                .iter()
                .zip(&clean)
                .map(|(a, b)| a.accel_mps2[axis] - b.accel_mps2[axis]);
            let want = spec.accel_noise_mps2_rhz * fs.sqrt();
            let got = std_dev(acc);
            assert!((got / want - 1.0).abs() < 0.03, "accel {axis} sigma {got} vs {want}");
        }
    }

    #[test]
    fn bias_instability_is_a_stationary_gauss_markov_process() {
        let b = dph_to_rps(0.05);
        let spec = SensorSpec {
            gyro_bias_instability_rps: b,
            ..perfect_sensor()
        };
        let mut p = plan(spec, 1.0, 20_000.0);
        p.stations.truncate(1);
        let noisy: Vec<Sample> = PointSimulator::new(&p).collect();
        p.spec = perfect_sensor();
        let clean: Vec<Sample> = PointSimulator::new(&p).collect();
        let gm: Vec<f64> = noisy.iter().zip(&clean).map(|(a, b)| a.gyro_rps - b.gyro_rps).collect();
        // T / Tc = 200 correlation times: the sample variance scatters by sqrt(Tc / T) =
        // 7 %, the sigma by 3.5 %; 3 of those.
        let got = std_dev(gm.iter().copied());
        assert!((got / b - 1.0).abs() < 0.105, "{got} vs {b}");
        // Correlated over Tc: neighbouring samples nearly equal, Tc apart about e^-1.
        let lag = |l: usize| gm.iter().zip(&gm[l..]).map(|(x, y)| x * y).sum::<f64>() / (gm.len() - l) as f64;
        let r1 = lag(1) / lag(0);
        let r100 = lag(100) / lag(0);
        assert!(r1 > 0.98, "{r1}");
        assert!((r100 - (-1f64).exp()).abs() < 0.15, "{r100}");
    }

    #[test]
    fn gyro_bias_and_drift_follow_the_truth() {
        let spec = SensorSpec {
            gyro_bias_rps: dph_to_rps(3.0),
            gyro_drift_rps_per_s: dph_to_rps(20.0) / 3600.0,
            ..perfect_sensor()
        };
        let noisy = PointSimulator::new(&plan(spec.clone(), 5.0, 10.0));
        let truth = noisy.truth().to_vec();
        let noisy: Vec<Sample> = noisy.collect();
        let clean: Vec<Sample> = PointSimulator::new(&plan(perfect_sensor(), 5.0, 10.0)).collect();
        for tr in &truth {
            let t_mid1 = tr.position_mid_s(0);
            for (a, b) in noisy.iter().zip(&clean) {
                // [start, end): a station at the same depth as the last one starts where it ends.
                if a.t_s >= tr.t_start_s && a.t_s < tr.t_end_s {
                    let want = tr.gyro_bias_rps + tr.gyro_drift_rps_per_s * (a.t_s - t_mid1);
                    assert!(
                        (a.gyro_rps - b.gyro_rps - want).abs() < 1e-17,
                        "{} {} {want}",
                        a.t_s,
                        a.gyro_rps - b.gyro_rps
                    );
                }
            }
        }
        // Over many stations: dw0 scatters about the survey bias by 10 %, dw1 by the spec.
        let many = PointSurveyPlan {
            stations: (0..2000).map(|i| station(10.0 * i as f64, 5.0, 0.0, None)).collect(),
            ..plan(spec.clone(), 5.0, 10.0)
        };
        let sim = PointSimulator::new(&many);
        let dw0 = sim.truth().iter().map(|t| t.gyro_bias_rps);
        let dw1 = sim.truth().iter().map(|t| t.gyro_drift_rps_per_s);
        let mean0 = dw0.clone().sum::<f64>() / 2000.0;
        assert!((mean0 / spec.gyro_bias_rps - 1.0).abs() < 0.01);
        assert!((std_dev(dw0) / (BIAS_STATION_VARIATION * spec.gyro_bias_rps) - 1.0).abs() < 0.1);
        assert!((std_dev(dw1) / spec.gyro_drift_rps_per_s - 1.0).abs() < 0.1);
    }

    #[test]
    fn systematic_errors_are_applied_as_drawn() {
        let spec = SensorSpec {
            gyro_g_sensitivity_rps_per_mps2: Vector3::new(1e-7, -2e-7, 3e-7),
            gyro_g_sensitivity_residual_rps_per_mps2: 1e-8,
            accel_bias_mps2: g_to_mps2(1e-3),
            accel_scale: 1e-3,
            ..perfect_sensor()
        };
        let sim = PointSimulator::new(&plan(spec.clone(), 5.0, 5.0));
        let e = sim.errors().clone();
        let k_residual = e.gyro_g_sensitivity_rps_per_mps2 - spec.gyro_g_sensitivity_rps_per_mps2;
        assert!(k_residual.norm() > 0.0 && k_residual.amax() < 6.0 * 1e-8);
        assert!(e.accel_bias_mps2.amax() > 0.0 && e.accel_bias_mps2.amax() < 6.0 * spec.accel_bias_mps2);
        let noisy: Vec<Sample> = sim.collect();
        let clean: Vec<Sample> = PointSimulator::new(&plan(perfect_sensor(), 5.0, 5.0)).collect();
        for (a, b) in noisy.iter().zip(&clean) {
            let n = b.accel_mps2;
            let k_n = e.gyro_g_sensitivity_rps_per_mps2.dot(&n);
            // Travel adds kinematic rates of up to 0.1 rad/s: compare to their rounding.
            assert!(
                (a.gyro_rps - b.gyro_rps - k_n).abs() < 1e-16,
                "{} {} {k_n}",
                a.t_s,
                a.gyro_rps - b.gyro_rps
            );
            let want = n.component_mul(&e.accel_scale.add_scalar(1.0)) + e.accel_bias_mps2;
            assert!((a.accel_mps2 - want).amax() < 1e-12);
        }
    }

    #[test]
    fn misalignments_are_drawn_per_survey_and_applied() {
        let spec = SensorSpec {
            gyro_misalignment_rad: 0.5f64.to_radians(),
            accel_misalignment_rad: 0.5f64.to_radians(),
            ..perfect_sensor()
        };
        let p = plan(spec.clone(), 5.0, 5.0);
        let sim = PointSimulator::new(&p);
        let e = sim.errors().clone();
        let (my, mz) = e.gyro_misalignment_rad;
        assert!(my != 0.0 && mz != 0.0 && my.abs().max(mz.abs()) < 6.0 * spec.gyro_misalignment_rad);
        let off = e.accel_misalignment - Matrix3::identity();
        assert!(off.diagonal().amax() == 0.0 && off.amax() > 0.0 && off.amax() < 6.0 * spec.accel_misalignment_rad);
        // Without misalignment nothing else moves: the other draws are the same.
        let clean = PointSimulator::new(&plan(perfect_sensor(), 5.0, 5.0));
        assert_eq!(sim.truth(), clean.truth());
        let axis = Vector3::new(1.0, my.tan(), mz.tan()).normalize();
        let site = p.site;
        let tr = clean.truth()[0].clone();
        let m = f_from_g(tr.azimuth_rad, tr.inclination_rad, tr.toolface_rad);
        let n = m.column(2) * site.gravity_mps2;
        let mut checked = 0;
        // The log starts at rest at the first station: its settle has no kinematic rate.
        for a in sim.take_while(|a| a.t_s < p.settle_s) {
            assert!((a.gyro_rps - axis.dot(&(m * site.earth_rate_enu_rps()))).abs() < 1e-15);
            assert!((a.accel_mps2 - e.accel_misalignment * n).amax() < 1e-12);
            checked += 1;
        }
        assert!(checked > 5);
    }

    #[test]
    fn travel_rates_are_the_derivatives_of_the_path() {
        // omega x = -dM/dt M^T (F relative to G, components in F), checked against eq. 16;
        // the axial specific force against d^2(md)/dt^2. In the ramps and the cruise.
        let sim = PointSimulator::new(&plan(perfect_sensor(), 5.0, 5.0));
        let g = sim.site.gravity_mps2;
        let mut checked = 0;
        for seg in sim
            .segments
            .iter()
            .filter(|s| matches!(s.motion, Motion::Travel { .. } | Motion::Turn { .. }))
        {
            for u in [0.02, 0.5, 0.97] {
                let t = seg.t0_s + u * (seg.t1_s - seg.t0_s);
                let m_at = |t: f64| {
                    let p = seg.at(t).pose;
                    f_from_g(p.azimuth_rad, p.inclination_rad, p.housing_toolface_rad + p.frame_rad)
                };
                let h = 1e-3;
                let omega = -(m_at(t + h) - m_at(t - h)) / (2.0 * h) * m_at(t).transpose();
                let (w, n, pose) = sim.signals(seg, t);
                let m = m_at(t);
                // omega = [w x] (skew): x = (2, 1), y = (0, 2), z = (1, 0).
                let kinematic = Vector3::new(omega[(2, 1)], omega[(0, 2)], omega[(1, 0)]);
                let earth = m * sim.site.earth_rate_enu_rps();
                // Central differences of step h: O(h^2) of the faster turns' rates.
                let tol = 1e-9 + 1e-6 * kinematic.norm();
                assert!((w - earth - kinematic).norm() < tol, "{} vs {}", w - earth, kinematic);
                let md = |t: f64| seg.at(t).pose.md_m;
                let md_acc = (md(t + h) - 2.0 * pose.md_m + md(t - h)) / (h * h);
                assert!(
                    (n.z - g * m[(2, 2)] + md_acc).abs() < 1e-3,
                    "{} vs {md_acc}",
                    g * m[(2, 2)] - n.z
                );
                checked += 1;
            }
        }
        assert!(checked >= 9);
    }

    #[test]
    fn invalid_plan_gives_an_empty_stream() {
        for bad in [
            PointSurveyPlan {
                stations: vec![],
                ..plan(perfect_sensor(), 5.0, 5.0)
            },
            plan(perfect_sensor(), 0.0, 5.0),
            plan(perfect_sensor(), f64::NAN, 5.0),
            plan(perfect_sensor(), 5.0, -1.0),
            PointSurveyPlan {
                travel_speed_mps: 0.0,
                ..plan(perfect_sensor(), 5.0, 5.0)
            },
        ] {
            assert!(bad.validate().is_err());
            let sim = PointSimulator::new(&bad);
            assert!(sim.truth().is_empty());
            assert_eq!(sim.count(), 0);
        }
        let mut p = plan(perfect_sensor(), 5.0, 5.0);
        p.stations[2].inclination_rad = 4.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("station 3 inclination_rad"), "{e}");
    }
}
