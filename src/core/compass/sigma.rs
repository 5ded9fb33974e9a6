//! Predicted sigmas of a station's answer (docs/METHOD.md section 6).
//!
//! `propagate` linearises the method itself: every error source of the sensor
//! specification perturbs the station's inputs the way the physical error would (a gyro
//! reading, an accelerometer axis, a frame stop), the station is solved again with the
//! same formula, and the changes, scaled by each source's sigma, add in quadrature. This
//! gives each method its own honest sigma, with no formula to keep in step with the
//! solver. `sensitivities` are those changes one component at a time, [`Breakdown`] their
//! squares summed by [`Source`] (the per-station budget, `core::budget::station`), and
//! `propagate` the total the compass reports. The paper's analytic forms (eqs. 8, 9 and
//! the gyro-only sigmas) are [`sigma_azimuth_eq5`] and [`sigma_azimuth_eq7`]; the tests
//! check the two against each other.

use super::{readings, CompassOptions, Estimate, Method};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::frames::{heading_of, r3};
use crate::core::sample::PositionMean;
use crate::units::wrap_pi;

/// 1-sigma predictions for one station, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sigmas {
    pub azimuth_rad: f64,
    pub inclination_rad: f64,
    pub heading_rad: f64,
    pub earth_rate_rps: f64,
    pub gravity_mps2: f64,
    /// The branch test's margin (`readings.rs`), rad/s.
    pub branch_margin_rps: f64,
}

impl Sigmas {
    fn from_variances(v: &[f64; OUTPUTS]) -> Sigmas {
        Sigmas {
            azimuth_rad: v[0].sqrt(),
            inclination_rad: v[1].sqrt(),
            heading_rad: v[2].sqrt(),
            earth_rate_rps: v[3].sqrt(),
            gravity_mps2: v[4].sqrt(),
            branch_margin_rps: v[5].sqrt(),
        }
    }
}

/// A change of azimuth or heading between -1 and +1 sigma of one source beyond which the
/// answer has changed branch (rad, 29 deg).
const BRANCH_JUMP_RAD: f64 = 0.5;

/// The ratio of least squares' profile sigma to the linearised gyro-noise sigma above
/// which the profile replaces it ([`Breakdown::widen_gyro_noise`]).
const PROFILE_SAME_WITHIN: f64 = 1.1;

/// The number of outputs propagated: azimuth, inclination, heading, earth rate, gravity,
/// the branch test's margin.
const OUTPUTS: usize = 6;

/// An error source of the sensor specification, as the budget splits them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Source {
    /// The gyro's averaged noise at each position's tau: angle random walk and the
    /// bias-instability floor (`SensorSpec::gyro_position_sigma_rps`).
    GyroNoise,
    /// The part of the gyro's bias and linear drift that the method does not cancel (only
    /// the paper's doubled correction leaves one: `dw1 tau` in wx2).
    GyroDrift,
    /// The gyro's residual g-sensitivity after calibration, per axis.
    GyroGSensitivity,
    /// The gyro axis' residual tilt toward y and toward z.
    GyroMisalignment,
    /// The accelerometers' residual bias, per axis.
    AccelBias,
    /// The accelerometers' scale-factor error, per axis.
    AccelScale,
    /// The accelerometers' averaged white noise at each position and axis.
    AccelNoise,
    /// The accelerometer triad's residual misalignment (each off-diagonal element).
    AccelMisalignment,
    /// The frame's stopping error at each position.
    FramePosition,
    /// The gyro's residual scale-factor error (one per survey: every reading of the earth
    /// rate off by the same fraction).
    GyroScale,
    /// The frame-angle sensor's reading error at each position (the frame stops where it
    /// stops; only the logged angle is off).
    FrameReading,
}

impl Source {
    /// Every source, in the order of the budget's columns.
    pub const ALL: [Source; 11] = [
        Source::GyroNoise,
        Source::GyroDrift,
        Source::GyroGSensitivity,
        Source::GyroMisalignment,
        Source::AccelBias,
        Source::AccelScale,
        Source::AccelNoise,
        Source::AccelMisalignment,
        Source::FramePosition,
        Source::GyroScale,
        Source::FrameReading,
    ];

    /// The name of the source in output keys (`gyro_noise_azimuth_deg`).
    pub fn name(self) -> &'static str {
        match self {
            Source::GyroNoise => "gyro_noise",
            Source::GyroDrift => "gyro_drift",
            Source::GyroGSensitivity => "gyro_g_sensitivity",
            Source::GyroMisalignment => "gyro_misalignment",
            Source::AccelBias => "accel_bias",
            Source::AccelScale => "accel_scale",
            Source::AccelNoise => "accel_noise",
            Source::AccelMisalignment => "accel_misalignment",
            Source::FramePosition => "frame_position",
            Source::GyroScale => "gyro_scale",
            Source::FrameReading => "frame_reading",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The change of the outputs that +1 sigma of one component of a source makes (a column
/// of the linearised solver), SI: azimuth, inclination, heading (rad), earth rate (rad/s),
/// gravity (m/s^2). Infinite where one sigma takes the formula out of its domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    pub source: Source,
    pub azimuth_rad: f64,
    pub inclination_rad: f64,
    pub heading_rad: f64,
    pub earth_rate_rps: f64,
    pub gravity_mps2: f64,
    pub branch_margin_rps: f64,
    /// The second-order change of each output at +-1 sigma (half the sum of the two
    /// changes): where the method is nonlinear over the source's sigma, the part that the
    /// central difference cancels.
    pub second_order: [f64; OUTPUTS],
}

impl Sensitivity {
    fn outputs(&self) -> [f64; OUTPUTS] {
        [
            self.azimuth_rad,
            self.inclination_rad,
            self.heading_rad,
            self.earth_rate_rps,
            self.gravity_mps2,
            self.branch_margin_rps,
        ]
    }
}

/// The mean squared errors of a station's outputs split by source, to second order.
///
/// A component of sigma s moves an output by `d1 e/s + d2 (e/s)^2` (d1 the
/// [`Sensitivity`], d2 its `second_order`), for e ~ N(0, s^2): variance `d1^2 + 2 d2^2` and
/// mean `d2`. The variances add over components; the means add too, and their sum enters
/// the mean squared error squared. Where the method is linear over its sigmas (almost
/// everywhere) d2 is nothing; near the horizontal, where the heading is found from the
/// curvature of the misfit rather than its slope, it is what keeps the sigma honest.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Breakdown {
    variances: [[f64; OUTPUTS]; Source::ALL.len()],
    means: [[f64; OUTPUTS]; Source::ALL.len()],
}

impl Breakdown {
    /// Sums the squared sensitivities (and the second-order means) by source.
    pub fn of_sensitivities(sens: &[Sensitivity]) -> Breakdown {
        let mut b = Breakdown::default();
        for s in sens {
            let i = s.source.index();
            for (o, d) in s.outputs().into_iter().enumerate() {
                let d2 = s.second_order[o];
                b.variances[i][o] += d * d + 2.0 * d2 * d2;
                b.means[i][o] += d2;
            }
        }
        b
    }

    /// The 1-sigma (root mean square) contribution of one source.
    pub fn of(&self, source: Source) -> Sigmas {
        let i = source.index();
        Sigmas::from_variances(&std::array::from_fn(|o| {
            self.variances[i][o] + self.means[i][o].powi(2)
        }))
    }

    /// All sources together (they are independent: variances add, and so do the means).
    pub fn total(&self) -> Sigmas {
        Sigmas::from_variances(&std::array::from_fn(|o| {
            let var: f64 = self.variances.iter().map(|v| v[o]).sum();
            let mean: f64 = self.means.iter().map(|m| m[o]).sum();
            var + mean * mean
        }))
    }

    /// Widens the gyro noise's share of the azimuth and the heading to `profile_rad` where
    /// that is larger: least squares' profile sigma of the heading (`lsq.rs`), which holds
    /// where the misfit is not quadratic over the noise (both angles turn with the heading
    /// about the vertical). Within [`PROFILE_SAME_WITHIN`] the two are the same sigma found
    /// two ways, and the linearised one stays. NaN (the closed forms) leaves the breakdown
    /// as it is.
    pub(crate) fn widen_gyro_noise(&mut self, profile_rad: f64) {
        let i = Source::GyroNoise.index();
        for o in [0, 2] {
            let linear = self.variances[i][o] + self.means[i][o].powi(2);
            if profile_rad > PROFILE_SAME_WITHIN * linear.sqrt() {
                self.variances[i][o] = profile_rad * profile_rad;
                self.means[i][o] = 0.0;
            }
        }
    }

    /// Marks the azimuth unbounded: the gyro cannot decide between it and the other
    /// branch (`readings.rs`), and no sigma bounds the answer.
    pub(crate) fn set_azimuth_unbounded(&mut self) {
        self.variances[Source::GyroNoise.index()][0] = f64::INFINITY;
    }

    /// Adds `weight` times another breakdown's variances and means (averages over
    /// toolface).
    pub fn add_scaled(&mut self, other: &Breakdown, weight: f64) {
        for (a, b) in self.variances.iter_mut().zip(&other.variances) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += weight * y;
            }
        }
        for (a, b) in self.means.iter_mut().zip(&other.means) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += weight * y;
            }
        }
    }
}

/// The outputs whose sensitivities are propagated.
fn outputs(positions: &[PositionMean], site: &Site, opts: &CompassOptions, e: &Estimate) -> [f64; OUTPUTS] {
    [
        e.azimuth_rad,
        e.inclination_rad,
        e.heading_rad,
        e.earth_rate_rps,
        e.gravity_mps2,
        readings::branch(positions, site, opts, &e.g_from_f1, &e.alternative).margin_rps,
    ]
}

/// A re-solve of a station's perturbed positions on the nominal answer's branch with its
/// method and formula (no re-selection: a perturbation must not switch formulas, nor least
/// squares its minimum); None outside the formula's domain. The caller knows the method.
pub(crate) type Resolve<'a> = &'a dyn Fn(&[PositionMean]) -> Option<Estimate>;

/// The largest averaged-gyro sigma of a station's positions (each at its own tau), rad/s:
/// the reading noise the closed forms' eq. (7) test and least squares' profile use.
pub(crate) fn largest_position_sigma_rps(positions: &[PositionMean], opts: &CompassOptions) -> f64 {
    positions
        .iter()
        .map(|p| opts.spec.gyro_position_sigma_rps(tau_of(p, opts)))
        .fold(0.0f64, f64::max)
}

/// Averaging time of a position: its logged duration, else the options' default.
pub(crate) fn tau_of(p: &PositionMean, opts: &CompassOptions) -> f64 {
    p.duration_s.filter(|d| *d > 0.0).unwrap_or(opts.default_tau_s)
}

/// The sensitivities of a station's answer to every component of every error source of
/// the specification (see the module doc): the solver is linearised about `nominal` by
/// central differences over +-1 sigma of each component.
///
/// Components: per position, the gyro's averaged noise (`SensorSpec::gyro_position_sigma_rps`
/// at the position's tau), the accelerometers' averaged noise on each axis, and the frame's
/// stopping error (the frame-angle sensor reads the true stop, so a method that uses it
/// is immune); per station, the accelerometers' bias and scale on each axis, the residual
/// g-sensitivity of the gyro on each axis, the gyro axis' tilt toward y and toward z, and
/// the six off-diagonal elements of the accelerometer triad's misalignment. The gyro's
/// constant bias and linear drift are estimated by every method and do not enter (the
/// paper's doubled correction makes its wx2 carry `dw1 tau`, which enters through the
/// drift term). A source of zero sigma has no component.
pub(crate) fn sensitivities(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
    resolve: Resolve,
) -> Vec<Sensitivity> {
    linearise(positions, site, opts, nominal, resolve, false).0
}

/// [`sensitivities`], and with `with_residuals` also the change of the answer's projected
/// gyro residuals under +1 sigma of each component (the misfit test's Jacobian,
/// `readings::misfit`; one column per component).
fn linearise(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
    resolve: Resolve,
    with_residuals: bool,
) -> (Vec<Sensitivity>, Vec<Vec<f64>>) {
    let spec = &opts.spec;
    let mut out = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let o0 = outputs(positions, site, opts, nominal);
    let omega_f1 = nominal.g_from_f1.transpose() * site.earth_rate_enu_rps();
    let rel = super::relative_frame_angles(positions);
    let mut add = |source: Source, perturb: &dyn Fn(&mut [PositionMean], f64), sigma: f64| {
        if sigma.is_nan() || sigma <= 0.0 {
            return;
        }
        let mut plus = positions.to_vec();
        perturb(&mut plus, sigma);
        let mut minus = positions.to_vec();
        perturb(&mut minus, -sigma);
        let mut d = [f64::INFINITY; OUTPUTS];
        let mut d2 = [f64::INFINITY; OUTPUTS];
        // Out of the formula's domain within one sigma of this source: unbounded.
        if let (Some(ep), Some(em)) = (resolve(&plus), resolve(&minus)) {
            if with_residuals {
                let rp = readings::residuals(&plus, site, opts, &ep.g_from_f1);
                let rm = readings::residuals(&minus, site, opts, &em.g_from_f1);
                columns.push(rp.iter().zip(&rm).map(|(a, b)| (a - b) / 2.0).collect());
            }
            let (op, om) = (outputs(&plus, site, opts, &ep), outputs(&minus, site, opts, &em));
            for i in 0..OUTPUTS {
                let (mut up, mut down) = (op[i] - o0[i], om[i] - o0[i]);
                if i == 0 || i == 2 {
                    (up, down) = (wrap_pi(up), wrap_pi(down));
                    // A jump this large within +-1 sigma is a change of branch, not a
                    // slope (exactly horizontal, a gyro in the cross-section cannot tell A
                    // from 180 deg - A): unbounded.
                    if up.abs().max(down.abs()) > BRANCH_JUMP_RAD {
                        (up, down) = (f64::INFINITY, f64::INFINITY);
                    }
                }
                // Central difference over +-sigma: the change one sigma of this source
                // makes; half the sum: the second-order part (Breakdown).
                d[i] = (up - down) / 2.0;
                d2[i] = (up + down) / 2.0;
            }
        }
        out.push(Sensitivity {
            source,
            azimuth_rad: d[0],
            inclination_rad: d[1],
            heading_rad: d[2],
            earth_rate_rps: d[3],
            gravity_mps2: d[4],
            branch_margin_rps: d[5],
            second_order: d2,
        });
    };
    // The earth rate seen in the frame of position k (its y and z rows feed a tilted gyro).
    let omega_at = |k: usize| r3(rel[k]) * omega_f1;

    for k in 0..positions.len() {
        let tau = tau_of(&positions[k], opts);
        add(
            Source::GyroNoise,
            &|ps: &mut [PositionMean], e| ps[k].gyro_rps += e,
            spec.gyro_position_sigma_rps(tau),
        );
        for axis in 0..3 {
            add(
                Source::AccelNoise,
                &|ps: &mut [PositionMean], e| ps[k].accel_mps2[axis] += e,
                spec.accel_position_sigma_mps2(tau),
            );
        }
        // The frame stops `e` past where it was meant to: the sensors see the attitude
        // turned by e about z, and the frame-angle sensor (if any) reads it.
        let omega_k = omega_at(k);
        let axis = opts.gyro_axis;
        add(
            Source::FramePosition,
            &|ps: &mut [PositionMean], e| {
                ps[k].gyro_rps += axis.dot(&(r3(e) * omega_k - omega_k));
                ps[k].accel_mps2 = r3(e) * ps[k].accel_mps2;
                if let Some(f) = ps[k].frame_rad.as_mut() {
                    *f += e;
                }
            },
            spec.frame_position_error_rad,
        );
        // The frame-angle sensor reads e off the stop: only the logged angle changes.
        add(
            Source::FrameReading,
            &|ps: &mut [PositionMean], e| {
                if let Some(f) = ps[k].frame_rad.as_mut() {
                    *f += e;
                }
            },
            spec.frame_angle_reading_error_rad,
        );
    }
    // A residual scale-factor error e adds e times the earth rate each position's gyro
    // sees.
    let axes = readings::axes_in_f1(positions, opts);
    let seen = readings::predicted_rates(&axes, site, &nominal.g_from_f1);
    add(
        Source::GyroScale,
        &|ps: &mut [PositionMean], e| ps.iter_mut().zip(&seen).for_each(|(p, w)| p.gyro_rps += e * w),
        spec.gyro_scale,
    );
    for axis in 0..3 {
        add(
            Source::AccelBias,
            &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.accel_mps2[axis] += e),
            spec.accel_bias_mps2,
        );
        add(
            Source::AccelScale,
            &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.accel_mps2[axis] *= 1.0 + e),
            spec.accel_scale,
        );
        add(
            Source::GyroGSensitivity,
            &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.gyro_rps += e * p.accel_mps2[axis]),
            spec.gyro_g_sensitivity_residual_rps_per_mps2,
        );
    }
    // A gyro axis tilted by e toward y (or z) of the frame also reads e times the rate
    // about that axis, at every position.
    let omegas: Vec<_> = (0..positions.len()).map(omega_at).collect();
    for toward in [1, 2] {
        add(
            Source::GyroMisalignment,
            &|ps: &mut [PositionMean], e| {
                ps.iter_mut()
                    .zip(&omegas)
                    .for_each(|(p, w)| p.gyro_rps += e * w[toward])
            },
            spec.gyro_misalignment_rad,
        );
    }
    // The triad reads (I + E) n: element (i, j) adds e n_j to axis i.
    for i in 0..3 {
        for j in (0..3).filter(|&j| j != i) {
            add(
                Source::AccelMisalignment,
                &|ps: &mut [PositionMean], e| ps.iter_mut().for_each(|p| p.accel_mps2[i] += e * p.accel_mps2[j]),
                spec.accel_misalignment_rad,
            );
        }
    }
    // A linear drift is removed exactly by the corrected forms and least squares; the
    // paper's form leaves `dw1 tau` in wx2 (section 9 item 2). Its size is set by the
    // specification's drift rate.
    if opts.method == Method::Paper {
        let t: Vec<f64> = positions.iter().map(|p| p.t_s).collect();
        add(
            Source::GyroDrift,
            &|ps: &mut [PositionMean], e| ps.iter_mut().zip(&t).for_each(|(p, tk)| p.gyro_rps += e * (tk - t[0])),
            spec.gyro_drift_rps_per_s,
        );
    }
    // Position 1's frame is the reference of the heading: its stopping error turns the
    // true heading with it, and only what the answer does beyond that is an error.
    if let Some(f1) = out.iter_mut().find(|s| s.source == Source::FramePosition) {
        let sigma = spec.frame_position_error_rad;
        let truth = |e: f64| heading_of(&(nominal.g_from_f1 * r3(e).transpose()));
        f1.heading_rad -= wrap_pi(truth(sigma) - truth(-sigma)) / 2.0;
    }
    (out, columns)
}

/// The station's variances split by source ([`sensitivities`] summed in squares).
pub(crate) fn breakdown(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
    resolve: Resolve,
) -> Breakdown {
    Breakdown::of_sensitivities(&sensitivities(positions, site, opts, nominal, resolve))
}

/// Propagates the specification's errors through the solver (see the module doc and
/// [`sensitivities`]): every source, added in quadrature.
pub(crate) fn propagate(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
    resolve: Resolve,
) -> Sigmas {
    breakdown(positions, site, opts, nominal, resolve).total()
}

/// [`breakdown`], and the Jacobian of the answer's projected gyro residuals for the
/// misfit test (`readings::misfit`).
pub(crate) fn breakdown_with_residuals(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
    resolve: Resolve,
) -> (Breakdown, Vec<Vec<f64>>) {
    let (sens, columns) = linearise(positions, site, opts, nominal, resolve, true);
    (Breakdown::of_sensitivities(&sens), columns)
}

/// Eq. (5)'s azimuth sigma from gyro errors alone (docs/METHOD.md section 6):
/// `sigma_A^2 = (cpsi^2 s1^2 + spsi^2 s2^2) / (Omega cphi cA)^2`, with `s1`, `s2` the
/// sigmas of wx1 and wx2 (equal in the paper: then `sigma_dw^2 / (Omega^2 cphi^2 cA^2)`).
///
/// # Units
/// Angles in rad, sigmas in rad/s; returns rad.
pub fn sigma_azimuth_eq5(azimuth_rad: f64, toolface_rad: f64, latitude_rad: f64, s1_rps: f64, s2_rps: f64) -> f64 {
    let (sp, cp) = toolface_rad.sin_cos();
    ((cp * s1_rps).powi(2) + (sp * s2_rps).powi(2)).sqrt()
        / (EARTH_RATE_RPS * latitude_rad.cos() * azimuth_rad.cos()).abs()
}

/// Eq. (9)'s gyro part, the azimuth sigma of eq. (7):
/// `dA = -dwx1 (cA ct cpsi + sA spsi)/(Omega cphi ct) + dwx2 (cA ct spsi - sA cpsi)/(Omega cphi ct)`;
/// with equal sigmas `sigma_dw^2 (sA^2 + cA^2 ct^2) / (Omega^2 cphi^2 ct^2)`.
///
/// # Units
/// Angles in rad, sigmas in rad/s; returns rad.
pub fn sigma_azimuth_eq7(
    azimuth_rad: f64,
    inclination_rad: f64,
    toolface_rad: f64,
    latitude_rad: f64,
    s1_rps: f64,
    s2_rps: f64,
) -> f64 {
    let (sa, ca) = azimuth_rad.sin_cos();
    let ct = inclination_rad.cos();
    let (sp, cp) = toolface_rad.sin_cos();
    let k = EARTH_RATE_RPS * latitude_rad.cos() * ct;
    let c1 = (ca * ct * cp + sa * sp) / k;
    let c2 = (ca * ct * sp - sa * cp) / k;
    ((c1 * s1_rps).powi(2) + (c2 * s2_rps).powi(2)).sqrt()
}

/// The sigmas of wx1 and wx2 from eq. (4) with independent readings of sigma `s`:
/// `wx1 = ((w01 + w02)/2 - w180)/2` gives `s sqrt(3/8)`; the corrected
/// `wx2 = (w90 - w270)/2 + (w02 - w01)/4` gives `s sqrt(5/8)`.
pub fn sigma_wx_eq4(s: f64) -> (f64, f64) {
    (s * (3.0f64 / 8.0).sqrt(), s * (5.0f64 / 8.0).sqrt())
}
