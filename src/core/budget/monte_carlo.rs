//! The statistics of a Monte Carlo of surveys: per station, the errors
//! of N simulated surveys against the truth become a median, 68 % and 95 % bands, a
//! sample standard deviation and the north/east/vertical sample covariance, to set beside
//! the analytic covariance of [`super::ipm`] (whose [`super::ipm::Ellipse::from_cov`] gives
//! both their horizontal ellipses).
//!
//! Pure: the surveys are simulated and processed elsewhere (`cmd::budget`); this module
//! only counts. Every statistic is a plain function of the errors in the order given, so a
//! Monte Carlo is as deterministic as its inputs.
//!
//! # Conventions
//! An error is computed minus true. Azimuth errors are wrapped to (-pi, pi]; north, east
//! and TVD (positive down) in metres; the horizontal error is `hypot(north, east)`.
//! Bands are central: the 68 % band runs from the 16th to the 84th percentile, the 95 %
//! band from the 2.5th to the 97.5th (for the horizontal error, which is never negative,
//! the 68th and 95th percentiles are the radii that hold that share of the surveys).
//! Percentiles interpolate linearly between order statistics (Hyndman and Fan type 7,
//! the default of R and NumPy).

use nalgebra::{Matrix3, Vector3};

/// Share of a normal distribution within one sigma: the 68 % band (0.6827).
pub const ONE_SIGMA_CONTENT: f64 = 0.682_689_492_137_085_9;

/// Share of a normal distribution within 1.96 sigma: the 95 % band.
pub const TWO_SIGMA_CONTENT: f64 = 0.95;

/// One survey's error at one station: computed minus true.
///
/// # Units
/// Radians (azimuth in (-pi, pi], None where the processing gave the station no azimuth:
/// a vertical station), metres (TVD positive down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationError {
    pub azimuth_rad: Option<f64>,
    pub inclination_rad: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub tvd_m: f64,
}

impl StationError {
    /// The horizontal (plan) error, m.
    pub fn horizontal_m(&self) -> f64 {
        self.north_m.hypot(self.east_m)
    }

    /// The position error as a north, east, vertical (down) vector, m.
    pub fn nev_m(&self) -> Vector3<f64> {
        Vector3::new(self.north_m, self.east_m, self.tvd_m)
    }
}

/// The percentiles of one error over the surveys (module doc: central bands).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    pub median: f64,
    pub lo68: f64,
    pub hi68: f64,
    pub lo95: f64,
    pub hi95: f64,
}

/// The distribution of one error over the surveys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Surveys that gave the quantity.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation about the mean (divisor n - 1; 0 for one survey).
    pub sigma: f64,
    pub band: Band,
}

/// Everything the Monte Carlo says about one station.
#[derive(Debug, Clone, PartialEq)]
pub struct StationStats {
    /// Surveys in which the station was solved.
    pub surveys: usize,
    /// None when no survey gave the station an azimuth (a vertical station).
    pub azimuth: Option<Spread>,
    pub inclination: Spread,
    pub north: Spread,
    pub east: Spread,
    pub tvd: Spread,
    /// The horizontal error: `band.median`; the radii holding 68 % and 95 % of the
    /// surveys are [`StationStats::horizontal_p68_m`] and `horizontal_p95_m`.
    pub horizontal: Spread,
    pub horizontal_p68_m: f64,
    pub horizontal_p95_m: f64,
    /// Sample covariance of (north, east, TVD) about the mean, m^2 (divisor n - 1).
    pub cov_nev_m2: Matrix3<f64>,
}

/// The `p` quantile (0..=1) of `sorted` (ascending, not empty), type 7: linear between
/// the order statistics at `(n - 1) p`.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let (a, b) = (sorted[lo], sorted[hi]);
    a + (h - lo as f64) * (b - a)
}

/// The spread of `values` (any order); None when empty.
pub fn spread(values: &[f64]) -> Option<Spread> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let mean = values.iter().sum::<f64>() / n as f64;
    let ss: f64 = values.iter().map(|x| (x - mean).powi(2)).sum();
    let sigma = if n > 1 { (ss / (n - 1) as f64).sqrt() } else { 0.0 };
    let tail68 = 0.5 * (1.0 - ONE_SIGMA_CONTENT);
    let tail95 = 0.5 * (1.0 - TWO_SIGMA_CONTENT);
    Some(Spread {
        n,
        mean,
        sigma,
        band: Band {
            median: quantile(&sorted, 0.5),
            lo68: quantile(&sorted, tail68),
            hi68: quantile(&sorted, 1.0 - tail68),
            lo95: quantile(&sorted, tail95),
            hi95: quantile(&sorted, 1.0 - tail95),
        },
    })
}

/// The sample covariance of vectors about their mean (divisor n - 1; zero for fewer than
/// two).
pub fn sample_covariance(v: &[Vector3<f64>]) -> Matrix3<f64> {
    let n = v.len();
    if n < 2 {
        return Matrix3::zeros();
    }
    let mean = v.iter().sum::<Vector3<f64>>() / n as f64;
    let ss: Matrix3<f64> = v
        .iter()
        .map(|x| {
            let d = x - mean;
            d * d.transpose()
        })
        .sum();
    ss / (n - 1) as f64
}

/// The statistics of one station from the errors of the surveys that solved it; None
/// when there are none.
pub fn station_stats(errors: &[StationError]) -> Option<StationStats> {
    let column = |f: &dyn Fn(&StationError) -> f64| spread(&errors.iter().map(f).collect::<Vec<_>>());
    let inclination = column(&|e| e.inclination_rad)?;
    let azimuths: Vec<f64> = errors.iter().filter_map(|e| e.azimuth_rad).collect();
    let mut horizontal: Vec<f64> = errors.iter().map(StationError::horizontal_m).collect();
    horizontal.sort_by(f64::total_cmp);
    let nev: Vec<Vector3<f64>> = errors.iter().map(StationError::nev_m).collect();
    Some(StationStats {
        surveys: errors.len(),
        azimuth: spread(&azimuths),
        inclination,
        north: column(&|e| e.north_m)?,
        east: column(&|e| e.east_m)?,
        tvd: column(&|e| e.tvd_m)?,
        horizontal: spread(&horizontal)?,
        horizontal_p68_m: quantile(&horizontal, ONE_SIGMA_CONTENT),
        horizontal_p95_m: quantile(&horizontal, TWO_SIGMA_CONTENT),
        cov_nev_m2: sample_covariance(&nev),
    })
}

/// Per station, the statistics over the surveys: `surveys[k][i]` is survey k's error at
/// station i (None where that survey did not solve it). Every survey must list the same
/// stations; a shorter list counts as unsolved at the missing ones.
pub fn stats_by_station(surveys: &[Vec<Option<StationError>>]) -> Vec<Option<StationStats>> {
    let stations = surveys.iter().map(Vec::len).max().unwrap_or(0);
    (0..stations)
        .map(|i| {
            let errors: Vec<StationError> = surveys.iter().filter_map(|s| s.get(i).copied().flatten()).collect();
            station_stats(&errors)
        })
        .collect()
}

/// The relative standard error of a sample standard deviation from `n` draws of a normal
/// distribution, `1 / sqrt(2 (n - 1))`: how far a Monte Carlo sigma may stray from the
/// true one by chance (1 sigma). Infinite below two draws.
pub fn sigma_relative_error(n: usize) -> f64 {
    if n < 2 {
        f64::INFINITY
    } else {
        1.0 / (2.0 * (n - 1) as f64).sqrt()
    }
}

/// The seed of survey `index` of a Monte Carlo seeded with `seed`: a SplitMix64 mix of
/// both, so that neighbouring indices (and neighbouring seeds) give unrelated streams and
/// a survey's answer does not depend on which thread ran it or in what order.
pub fn survey_seed(seed: u64, index: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03))
}

/// SplitMix64's output function (Steele, Lea and Flood 2014).
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn quantiles_follow_type_7() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        // (n - 1) p = 4 * 0.3 = 1.2: between 2 and 3.
        assert!((quantile(&v, 0.3) - 2.2).abs() < 1e-12);
        assert_eq!(quantile(&[7.0], 0.9), 7.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn normal_draws_give_their_sigma_and_bands() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let sigma = 2.5;
        let x: Vec<f64> = (0..40_000)
            .map(|_| {
                let z: f64 = StandardNormal.sample(&mut rng);
                1.0 + sigma * z
            })
            .collect();
        let s = spread(&x).unwrap();
        let tol = 4.0 * sigma_relative_error(x.len());
        assert!((s.sigma / sigma - 1.0).abs() < tol, "{}", s.sigma);
        assert!((s.mean - 1.0).abs() < 4.0 * sigma / (x.len() as f64).sqrt());
        // The 68 % band of a normal is mean +- sigma, the 95 % one +- 1.96 sigma.
        assert!((s.band.hi68 - s.band.lo68 - 2.0 * sigma).abs() < 0.05 * sigma);
        assert!((s.band.hi95 - s.band.lo95 - 2.0 * 1.959_964 * sigma).abs() < 0.1 * sigma);
        assert!((s.band.median - 1.0).abs() < 0.05 * sigma);
    }

    #[test]
    fn covariance_and_ellipse_of_a_known_gaussian() {
        // N and E correlated: sigma_n 3, sigma_e 1, rho 0.5; TVD independent, 0.2.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut draw = || -> f64 { StandardNormal.sample(&mut rng) };
        let errors: Vec<StationError> = (0..50_000)
            .map(|_| {
                let (a, b, c) = (draw(), draw(), draw());
                StationError {
                    azimuth_rad: None,
                    inclination_rad: 0.0,
                    north_m: 3.0 * a,
                    east_m: 0.5 * a + 0.75f64.sqrt() * b,
                    tvd_m: 0.2 * c,
                }
            })
            .collect();
        let st = station_stats(&errors).unwrap();
        let c = st.cov_nev_m2;
        assert!((c[(0, 0)] / 9.0 - 1.0).abs() < 0.03);
        assert!((c[(1, 1)] - 1.0).abs() < 0.03);
        assert!((c[(0, 1)] - 1.5).abs() < 0.06);
        assert!((c[(2, 2)] / 0.04 - 1.0).abs() < 0.03);
        assert!(st.azimuth.is_none());
        // The radii that hold 68 % and 95 % of the surveys lie above the median radius.
        assert!(st.horizontal_p68_m > st.horizontal.band.median);
        assert!(st.horizontal_p95_m > st.horizontal_p68_m);
    }

    #[test]
    fn unsolved_stations_are_left_out() {
        let e = |x: f64| StationError {
            azimuth_rad: Some(x),
            inclination_rad: x,
            north_m: x,
            east_m: -x,
            tvd_m: 0.0,
        };
        let surveys = vec![
            vec![Some(e(1.0)), None],
            vec![Some(e(3.0)), Some(e(2.0))],
            vec![Some(e(2.0))],
        ];
        let st = stats_by_station(&surveys);
        assert_eq!(st.len(), 2);
        let a = st[0].as_ref().unwrap();
        assert_eq!(a.surveys, 3);
        assert_eq!(a.north.band.median, 2.0);
        assert_eq!(a.north.sigma, 1.0);
        let b = st[1].as_ref().unwrap();
        assert_eq!(b.surveys, 1);
        assert_eq!(b.north.sigma, 0.0);
        assert!(stats_by_station(&[vec![None]])[0].is_none());
    }

    #[test]
    fn survey_seeds_are_distinct_and_stable() {
        let seeds: std::collections::BTreeSet<u64> = (0..10_000).map(|k| survey_seed(1, k)).collect();
        assert_eq!(seeds.len(), 10_000);
        assert_ne!(survey_seed(1, 0), survey_seed(2, 0));
        assert_eq!(survey_seed(7, 3), survey_seed(7, 3));
    }
}
