//! Point compassing: azimuth, inclination and the gyro's drift terms from the five frame
//! positions of one station (docs/METHOD.md section 4).
//!
//! Three methods share one interface:
//! - [`Method::Paper`]: the paper's closed form exactly as its table was computed (eq. 4
//!   with the doubled drift correction, docs/METHOD.md section 9 item 2), eqs. (5)-(7) chosen
//!   by the paper's rule |tan A| < 1/cos(theta), eq. (13) for vertical stations;
//! - [`Method::Closed`]: the corrected closed form (section 4), choosing (5) or (7) by the
//!   smaller predicted sigma;
//! - [`Method::Lsq`] (default): least squares over all positions at their measured frame
//!   angles and times, one attitude for inclined and vertical stations alike.
//!
//! Every method's answer carries predicted sigmas ([`sigma`]) and the QC checks.
//!
//! Conventions (docs/METHOD.md section 2): azimuth A of the down-hole direction clockwise from
//! north in [0, 2 pi); inclination theta from the vertical; toolface psi01 of the frame at
//! position 1, psi = 0 puts +y on the high side, in [0, 2 pi); heading Phi0 of the frame at
//! position 1 as defined by [`crate::core::frames::g_from_body_small_tilt`].

mod closed;
mod continuity;
mod lsq;
mod readings;
pub mod sigma;

pub use continuity::{decide_branches, BranchDecision};
pub use readings::{branch_z, Misfit};

use crate::core::earth::Site;
use crate::core::qc::flag::Flag;
use crate::core::sample::{PositionMean, StationPositions};
use crate::core::sensor::SensorSpec;
use nalgebra::{Matrix3, Vector3};

/// The compassing method (`--method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The paper's printed formulas, to reproduce its table.
    Paper,
    /// The corrected closed form, (5) or (7) by the smaller predicted sigma.
    Closed,
    /// Least squares over the five positions (default).
    #[default]
    Lsq,
}

impl Method {
    /// Every method, in the order of the help text.
    pub const ALL: [Method; 3] = [Method::Paper, Method::Closed, Method::Lsq];

    /// The method called `name` (`paper`, `closed`, `lsq`).
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Paper => "paper",
            Method::Closed => "closed",
            Method::Lsq => "lsq",
        }
    }
}

/// Which azimuth formula produced an answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formula {
    /// Eq. (5): sin A from the earth-rate components; its error does not grow with sec theta.
    Eq5,
    /// Eq. (7): tan A.
    Eq7,
    /// Eq. (13): the frame heading of a vertical station.
    Eq13,
    /// Least squares over all positions.
    Lsq,
}

impl Formula {
    pub fn name(self) -> &'static str {
        match self {
            Formula::Eq5 => "eq5",
            Formula::Eq7 => "eq7",
            Formula::Eq13 => "eq13",
            Formula::Lsq => "lsq",
        }
    }
}

/// Settings of a compassing run.
#[derive(Debug, Clone, PartialEq)]
pub struct CompassOptions {
    pub method: Method,
    /// The sensor specification the predicted sigmas come from.
    pub spec: SensorSpec,
    /// Averaging time assumed for a position whose duration is not known, s.
    pub default_tau_s: f64,
    /// Below this inclination the hole has no azimuth: `azimuth` is None and the frame
    /// heading (eq. 13) carries the gyro's answer, rad.
    pub vertical_rad: f64,
    /// The gyro's sensitive axis in F (from the calibration's misalignment; x when neutral).
    pub gyro_axis: Vector3<f64>,
    /// A QC check fails when the measured value is further than this many predicted
    /// sigmas from the expected one.
    pub qc_sigmas: f64,
}

impl Default for CompassOptions {
    fn default() -> Self {
        CompassOptions {
            method: Method::Lsq,
            spec: SensorSpec::default(),
            default_tau_s: crate::core::sensor::DEFAULT_TAU_S,
            vertical_rad: 0.3f64.to_radians(),
            gyro_axis: Vector3::x(),
            qc_sigmas: 3.0,
        }
    }
}

/// What a solver finds from the positions of one station (before the vertical/inclined
/// decision and the sigmas). SI units.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Estimate {
    /// Attitude of the frame at position 1: takes its F components to ENU.
    pub g_from_f1: Matrix3<f64>,
    pub inclination_rad: f64,
    /// The azimuth of the solver's formula; meaningless for a vertical station.
    pub azimuth_rad: f64,
    pub heading_rad: f64,
    pub toolface_rad: f64,
    /// Earth-rate components along the frame's x and y at position 1, drift removed, rad/s.
    pub wx1_rps: f64,
    pub wx2_rps: f64,
    /// Gyro bias at position 1's mid-time, rad/s, and its linear drift, rad/s per s.
    pub bias_rps: f64,
    pub drift_rps_per_s: f64,
    /// Measured horizontal earth rate, rad/s.
    pub earth_rate_rps: f64,
    /// Measured gravity magnitude (mean over positions), m/s^2.
    pub gravity_mps2: f64,
    pub formula: Formula,
    /// The competing attitude of the branch test (`readings.rs`): least squares' other
    /// minimum, or the mirror attitude (azimuth 180 deg - A).
    pub alternative: Matrix3<f64>,
    /// What the solver did beyond its rule (a fallback), for the station's note.
    pub note: Option<String>,
    /// Least squares: the heading's sigma from the gyro noise by the profile of the misfit
    /// (`lsq.rs`), rad; NaN for the closed forms and the sigma propagation's re-solves.
    pub profile_sigma_rad: f64,
}

/// The answer for one station, SI units (converted at the edges).
#[derive(Debug, Clone, PartialEq)]
pub struct StationSolution {
    pub station: usize,
    pub md_m: f64,
    pub method: Method,
    pub formula: Option<Formula>,
    /// Inclination, rad, [0, pi]; None when the station could not be solved.
    pub inclination_rad: Option<f64>,
    /// Azimuth, rad, [0, 2 pi); None for vertical or unsolved stations.
    pub azimuth_rad: Option<f64>,
    /// Frame toolface at position 1, rad, [0, 2 pi).
    pub toolface_rad: Option<f64>,
    /// Frame heading Phi0 (eq. 13), rad, [0, 2 pi): given where `azimuth_rad` is None.
    pub heading_rad: Option<f64>,
    pub wx1_rps: Option<f64>,
    pub wx2_rps: Option<f64>,
    pub bias_rps: Option<f64>,
    pub drift_rps_per_s: Option<f64>,
    pub earth_rate_rps: Option<f64>,
    pub earth_rate_expected_rps: f64,
    pub gravity_mps2: Option<f64>,
    pub gravity_expected_mps2: f64,
    pub sigma_azimuth_rad: Option<f64>,
    pub sigma_inclination_rad: Option<f64>,
    pub sigma_heading_rad: Option<f64>,
    pub sigma_earth_rate_rps: Option<f64>,
    pub sigma_gravity_mps2: Option<f64>,
    /// Where the branch test (`readings.rs`) cannot tell the answer from the other branch
    /// (near the horizontal, the mirror 180 deg - A), that branch's azimuth, rad.
    pub azimuth_alt_rad: Option<f64>,
    /// The azimuth's sigma on its branch, rad: `sigma_azimuth_rad` gives it only where
    /// the branch is decided (by the gyro, or by a survey's continuity or hint).
    pub sigma_azimuth_branch_rad: Option<f64>,
    /// What decided the azimuth's branch (`continuity.rs`); None without an azimuth.
    pub azimuth_decided_by: Option<BranchDecision>,
    /// The branch test's statistic, in sigmas (decided above `qc_sigmas` + 1); None for
    /// vertical and unsolved stations.
    pub branch_z: Option<f64>,
    /// The misfit test of a least-squares answer (`readings.rs`); None where no direction
    /// is left to test or the method is a closed form.
    pub misfit: Option<Misfit>,
    /// Failed QC checks, in the order made (printed by [`Flag::name`]): `earth_rate`,
    /// `gravity`, `ambiguous`, `unbounded`, `nonlinear`, `misfit`, `missing_position`,
    /// `short_position`, `outliers`, `unsolved`; a survey adds `repeatability`, a continuous run its
    /// own flags.
    pub qc: Vec<Flag>,
    /// Why a station was not solved, when it was not.
    pub note: Option<String>,
    /// Samples its positions left out of their means as outliers (the station finder's
    /// robust averaging); None where the input does not say (a summary without the
    /// `rejected` column, a continuous run's depth station).
    pub rejected_samples: Option<usize>,
}

impl StationSolution {
    /// A station at `md_m` with nothing measured yet: every answer None, the site's
    /// expected earth rate and gravity, no QC entries.
    pub fn empty(station: usize, md_m: f64, method: Method, site: &Site) -> Self {
        StationSolution {
            station,
            md_m,
            method,
            formula: None,
            inclination_rad: None,
            azimuth_rad: None,
            toolface_rad: None,
            heading_rad: None,
            wx1_rps: None,
            wx2_rps: None,
            bias_rps: None,
            drift_rps_per_s: None,
            earth_rate_rps: None,
            earth_rate_expected_rps: site.horizontal_earth_rate_rps(),
            gravity_mps2: None,
            gravity_expected_mps2: site.gravity_mps2,
            sigma_azimuth_rad: None,
            sigma_inclination_rad: None,
            sigma_heading_rad: None,
            sigma_earth_rate_rps: None,
            sigma_gravity_mps2: None,
            azimuth_alt_rad: None,
            sigma_azimuth_branch_rad: None,
            azimuth_decided_by: None,
            branch_z: None,
            misfit: None,
            qc: Vec::new(),
            note: None,
            rejected_samples: None,
        }
    }
}

/// Solves one station.
///
/// # Units
/// SI in, SI out; see [`StationSolution`] for ranges.
pub fn solve_station(st: &StationPositions, site: &Site, opts: &CompassOptions) -> StationSolution {
    let mut sol = StationSolution::empty(st.station, st.md_m, opts.method, site);
    sol.rejected_samples = st.rejected();
    sol.qc = st.problems.iter().map(|p| p.qc_flag()).collect();
    sol.qc.dedup();
    let est = match estimate(&st.positions, site, opts) {
        Ok(e) => e,
        Err(why) => {
            sol.qc.push(Flag::Unsolved);
            sol.note = Some(why);
            return sol;
        }
    };
    let vertical = est.inclination_rad < opts.vertical_rad;
    let lsq = opts.method == Method::Lsq;
    let (sig, jacobian) = if lsq {
        let resolve = |p: &[PositionMean]| resolve(p, site, opts, &est);
        let (mut b, jacobian) = sigma::breakdown_with_residuals(&st.positions, site, opts, &est, &resolve);
        b.widen_gyro_noise(est.profile_sigma_rad);
        let sig = b.total();
        (sig, jacobian)
    } else {
        (propagate(&st.positions, site, opts, &est), Vec::new())
    };
    // A closed form is checked against least squares on the same readings: where their
    // azimuths differ by more than k times the closed form's sigma and least squares'
    // profile sigma together, the closed form's linearisation does not hold (near the
    // horizontal, or eq. 5 next to |sin A| = 1).
    let mut nonlinear = false;
    if !lsq && !vertical {
        let by_lsq = CompassOptions {
            method: Method::Lsq,
            ..opts.clone()
        };
        if let Ok(l) = lsq::solve(&st.positions, site, &by_lsq, None) {
            let apart = crate::units::wrap_pi(l.azimuth_rad - est.azimuth_rad).abs();
            nonlinear = !within(apart, opts.qc_sigmas * sig.azimuth_rad.hypot(l.profile_sigma_rad));
        }
    }
    let k = opts.qc_sigmas;
    let finite = |x: f64| x.is_finite().then_some(x);
    sol.note = est.note.clone();
    sol.formula = Some(est.formula);
    sol.inclination_rad = Some(est.inclination_rad);
    sol.toolface_rad = Some(est.toolface_rad);
    let answer_sigma = if vertical {
        sol.heading_rad = Some(est.heading_rad);
        sol.sigma_heading_rad = finite(sig.heading_rad);
        sig.heading_rad
    } else {
        sol.azimuth_rad = Some(est.azimuth_rad);
        sol.sigma_azimuth_rad = finite(sig.azimuth_rad);
        sig.azimuth_rad
    };
    sol.sigma_inclination_rad = finite(sig.inclination_rad);
    sol.wx1_rps = Some(est.wx1_rps);
    sol.wx2_rps = Some(est.wx2_rps);
    sol.bias_rps = Some(est.bias_rps);
    sol.drift_rps_per_s = Some(est.drift_rps_per_s);
    sol.earth_rate_rps = Some(est.earth_rate_rps);
    sol.gravity_mps2 = Some(est.gravity_mps2);
    sol.sigma_earth_rate_rps = finite(sig.earth_rate_rps);
    sol.sigma_gravity_mps2 = finite(sig.gravity_mps2);
    // A sigma that is not finite: one sigma of some source takes the method out of its
    // domain or across a branch, and no bound can be given for the answer.
    if !answer_sigma.is_finite() || !sig.inclination_rad.is_finite() {
        sol.qc.push(Flag::Unbounded);
    }
    if nonlinear {
        sol.qc.push(Flag::Nonlinear);
    }
    // The branch test (readings.rs): does the data decide between the answer and the other
    // branch?
    if !vertical {
        let (z, alt) = branch_test(&st.positions, site, opts, &est, &sig);
        sol.branch_z = finite(z);
        sol.azimuth_decided_by = Some(BranchDecision::Gyro);
        sol.sigma_azimuth_branch_rad = sol.sigma_azimuth_rad;
        if let Some(alt) = alt {
            // Undecided: both branches, and no sigma (it would bound one of them only).
            sol.qc.push(Flag::Ambiguous);
            sol.azimuth_alt_rad = Some(alt);
            sol.azimuth_decided_by = Some(BranchDecision::Undecided);
            sol.sigma_azimuth_rad = None;
        }
    }
    // QC against the error model, not a fixed number. A check whose tolerance is not
    // finite, or so wide that it could not tell the expected value from nothing, cannot be
    // computed: it fails.
    let er_tol = earth_rate_tolerance_rps(k, sig.earth_rate_rps, sol.earth_rate_expected_rps);
    let er_off = (est.earth_rate_rps - sol.earth_rate_expected_rps).abs();
    if !within(er_off, er_tol) || !within(er_tol, sol.earth_rate_expected_rps) {
        sol.qc.push(Flag::EarthRate);
    }
    let g_tol = gravity_tolerance_mps2(k, sig.gravity_mps2, site.gravity_mps2);
    if !within((est.gravity_mps2 - site.gravity_mps2).abs(), g_tol) || !within(g_tol, site.gravity_mps2) {
        sol.qc.push(Flag::Gravity);
    }
    // The misfit test (least squares): the readings left unexplained, against what the
    // specification allows, at the same false-alarm rate as a k-sigma check.
    if lsq && answer_sigma.is_finite() {
        let r = readings::residuals(&st.positions, site, opts, &est.g_from_f1);
        sol.misfit = readings::misfit(&st.positions, opts, &est.g_from_f1, &r, &jacobian);
        let alarm = 1.0 - crate::core::allan::edf::gamma_p(0.5, k * k / 2.0);
        if sol.misfit.is_some_and(|m| m.p_value < alarm) {
            sol.qc.push(Flag::Misfit);
        }
    }
    sol
}

/// `x <= bound`, false where either is NaN: a check that cannot be computed fails.
fn within(x: f64, bound: f64) -> bool {
    x <= bound
}

/// The branch test of an inclined station's answer (`readings.rs`): its statistic, and
/// the other branch's azimuth where the data do not decide between the two. Where the
/// two branches are the same answer within k sigmas the test does not matter (None).
pub(crate) fn branch_test(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    est: &Estimate,
    sig: &sigma::Sigmas,
) -> (f64, Option<f64>) {
    let k = opts.qc_sigmas;
    let br = readings::branch(positions, site, opts, &est.g_from_f1, &est.alternative);
    let z = branch_z(br.margin_rps, br.separation_rps, sig.branch_margin_rps);
    let (_, alt_azimuth, _) = angles_of(&est.alternative);
    let apart = crate::units::wrap_pi(alt_azimuth - est.azimuth_rad).abs();
    let same_answer = sig.azimuth_rad.is_finite() && apart <= k * sig.azimuth_rad;
    let decided = z > k + readings::BRANCH_EXTRA_SIGMAS;
    (z, (!decided && !same_answer).then_some(alt_azimuth))
}

/// The earth-rate QC tolerance of a station: `k` predicted sigmas of the measured
/// horizontal earth rate, the sigma floored at 1e-3 of the expected rate so that an
/// error-free specification does not fail every station on rounding.
///
/// # Units
/// rad/s in and out; `k` a number of sigmas.
pub fn earth_rate_tolerance_rps(k: f64, sigma_rps: f64, expected_rps: f64) -> f64 {
    k * sigma_rps.max(1e-3 * expected_rps)
}

/// The gravity QC tolerance of a station: `k` predicted sigmas of the measured |g|, the
/// sigma floored at 1e-6 of the expected gravity (as [`earth_rate_tolerance_rps`]).
///
/// # Units
/// m/s^2 in and out; `k` a number of sigmas.
pub fn gravity_tolerance_mps2(k: f64, sigma_mps2: f64, expected_mps2: f64) -> f64 {
    k * sigma_mps2.max(1e-6 * expected_mps2)
}

/// Runs the chosen method's solver.
pub(crate) fn estimate(positions: &[PositionMean], site: &Site, opts: &CompassOptions) -> Result<Estimate, String> {
    match opts.method {
        Method::Paper => closed::solve(positions, site, opts, closed::Variant::Paper, None),
        Method::Closed => closed::solve(positions, site, opts, closed::Variant::Corrected, None),
        Method::Lsq => lsq::solve(positions, site, opts, None),
    }
}

/// Re-solves `positions` on `nominal`'s branch with its method and formula (no
/// re-selection: a perturbation must not switch formulas, nor least squares its minimum):
/// the propagation's [`sigma::Resolve`].
pub(crate) fn resolve(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
) -> Option<Estimate> {
    let formula = nominal.formula;
    match opts.method {
        Method::Lsq => {
            let north = nominal.g_from_f1.row(1).transpose();
            lsq::solve(positions, site, opts, Some(&north)).ok()
        }
        Method::Paper => closed::solve(positions, site, opts, closed::Variant::Paper, Some(formula)).ok(),
        Method::Closed => closed::solve(positions, site, opts, closed::Variant::Corrected, Some(formula)).ok(),
    }
}

/// The station's variances split by source, re-solved by its method ([`sigma::breakdown`]).
pub(crate) fn breakdown(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
) -> sigma::Breakdown {
    sigma::breakdown(positions, site, opts, nominal, &|p: &[PositionMean]| {
        resolve(p, site, opts, nominal)
    })
}

/// The specification's errors propagated through the method's solver ([`sigma::propagate`]).
pub(crate) fn propagate(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    nominal: &Estimate,
) -> sigma::Sigmas {
    breakdown(positions, site, opts, nominal).total()
}

/// Nominal frame angles of the five positions relative to position 1, rad.
pub(crate) const NOMINAL_RAD: [f64; 5] = [
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::PI,
    3.0 * std::f64::consts::FRAC_PI_2,
    0.0,
];

/// The angle of each position's frame relative to position 1, rad: from the frame-angle
/// sensor where logged, else the nominal 90-degree steps.
pub(crate) fn relative_frame_angles(positions: &[PositionMean]) -> Vec<f64> {
    let f1 = positions.first().and_then(|p| p.frame_rad);
    positions
        .iter()
        .map(|p| match (p.frame_rad, f1) {
            (Some(f), Some(f1)) => f - f1,
            _ => NOMINAL_RAD[(p.position as usize).clamp(1, 5) - 1],
        })
        .collect()
}

/// The mean specific force of a station expressed in the frame of position 1, with the
/// positions weighted so the four frame directions count equally (1 and 5 share
/// direction 0): the accelerometers' x and y biases then cancel, as a carousel's should.
pub(crate) fn gravity_in_f1(positions: &[PositionMean], rel: &[f64]) -> Vector3<f64> {
    let five = positions.len() == 5;
    let mut sum = Vector3::zeros();
    let mut wsum = 0.0;
    for (k, (p, &d)) in positions.iter().zip(rel).enumerate() {
        let w = if five && (k == 0 || k == 4) { 0.5 } else { 1.0 };
        sum += w * (crate::core::frames::rz_active(d) * p.accel_mps2);
        wsum += w;
    }
    sum / wsum
}

/// Mean measured gravity magnitude over the positions, m/s^2.
pub(crate) fn mean_gravity(positions: &[PositionMean]) -> f64 {
    positions.iter().map(|p| p.accel_mps2.norm()).sum::<f64>() / positions.len().max(1) as f64
}

/// Inclination and azimuth of the down-hole direction, and the frame heading, from the
/// attitude of the frame at position 1 (F1 -> ENU).
pub(crate) fn angles_of(g_from_f1: &Matrix3<f64>) -> (f64, f64, f64) {
    // The probe axis z (up-hole) in ENU is the third column; down-hole is its negative.
    let z = g_from_f1.column(2);
    let inclination = z.x.hypot(z.y).atan2(z.z);
    let azimuth = crate::units::wrap_2pi((-z.x).atan2(-z.y));
    (inclination, azimuth, crate::core::frames::heading_of(g_from_f1))
}

#[cfg(test)]
mod tests;
