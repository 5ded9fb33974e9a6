//! Deciding an ambiguous station's branch from the survey around it.
//!
//! Where the gyro cannot tell the azimuth A from the other branch (QC `ambiguous`,
//! `readings.rs`), a survey still knows where the hole was heading: the stations above and
//! below whose branch the gyro did decide, or, without them, a hint such as the planned
//! azimuth. The reference is the neighbours' azimuth interpolated in measured depth (the
//! nearest gyro-decided station on each side; the one there is where only one side has
//! one), else the hint. A branch is taken when the reference is nearer to it than to the
//! other by more than k times the sigmas involved (the station's and the neighbour's);
//! otherwise the station stays undecided (no sigma: it would bound one branch only). A
//! decided station gets its branch's sigma back, keeps its `ambiguous` QC entry (the gyro
//! did not decide it) and says what did: [`BranchDecision`].

use super::StationSolution;
use crate::units::wrap_pi;

/// What decided an inclined station's azimuth branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BranchDecision {
    /// The gyro's own branch test.
    Gyro,
    /// The azimuth of the gyro-decided stations above and below.
    Continuity,
    /// The azimuth hint (`--azimuth-hint`).
    Hint,
    /// Nothing: both branches remain (`azimuth_alt_deg`).
    Undecided,
}

impl BranchDecision {
    pub fn name(self) -> &'static str {
        match self {
            BranchDecision::Gyro => "gyro",
            BranchDecision::Continuity => "continuity",
            BranchDecision::Hint => "hint",
            BranchDecision::Undecided => "undecided",
        }
    }
}

/// Decides the branch of every undecided station of a survey (module doc), in place:
/// where a reference decides it, the azimuth becomes the branch nearer the reference (the
/// other is kept in `azimuth_alt_rad`) and `azimuth_decided_by` says which rule decided.
///
/// # Units
/// `hint_rad` an azimuth in rad; `k` a number of sigmas.
pub fn decide_branches(solutions: &mut [StationSolution], hint_rad: Option<f64>, k: f64) {
    // (md, azimuth, sigma) of the stations the gyro decided.
    let decided: Vec<(f64, f64, f64)> = solutions
        .iter()
        .filter(|s| s.azimuth_decided_by == Some(BranchDecision::Gyro))
        .filter_map(|s| Some((s.md_m, s.azimuth_rad?, s.sigma_azimuth_rad?)))
        .collect();
    for s in solutions.iter_mut() {
        if s.azimuth_decided_by != Some(BranchDecision::Undecided) {
            continue;
        }
        let (Some(a), Some(alt)) = (s.azimuth_rad, s.azimuth_alt_rad) else {
            continue;
        };
        let sigma = s.sigma_azimuth_branch_rad.unwrap_or(f64::INFINITY);
        // The nearest in depth on each side (an out-run lists its stations upwards).
        let above = decided
            .iter()
            .filter(|d| d.0 < s.md_m)
            .max_by(|x, y| x.0.total_cmp(&y.0));
        let below = decided
            .iter()
            .filter(|d| d.0 > s.md_m)
            .min_by(|x, y| x.0.total_cmp(&y.0));
        let reference = match (above, below) {
            (Some(u), Some(l)) => {
                let w = (s.md_m - u.0) / (l.0 - u.0);
                Some((u.1 + w * wrap_pi(l.1 - u.1), u.2.max(l.2), BranchDecision::Continuity))
            }
            (Some(n), None) | (None, Some(n)) => Some((n.1, n.2, BranchDecision::Continuity)),
            (None, None) => hint_rad.map(|h| (h, 0.0, BranchDecision::Hint)),
        };
        let Some((r, sigma_ref, how)) = reference else {
            continue;
        };
        let (da, dalt) = (wrap_pi(a - r).abs(), wrap_pi(alt - r).abs());
        let margin = k * sigma.hypot(sigma_ref);
        if (da - dalt).abs() <= margin {
            continue;
        }
        if dalt < da {
            s.azimuth_rad = Some(alt);
            s.azimuth_alt_rad = Some(a);
        }
        // Decided: the branch's sigma (the mirror branch's is the same to first order).
        s.sigma_azimuth_rad = s.sigma_azimuth_branch_rad;
        s.azimuth_decided_by = Some(how);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::compass::Method;
    use crate::core::earth::Site;

    fn station(n: usize, md_m: f64, az_deg: f64, alt_deg: Option<f64>) -> StationSolution {
        let site = Site::at_latitude(1.0);
        StationSolution {
            inclination_rad: Some(1.5),
            azimuth_rad: Some(az_deg.to_radians()),
            sigma_azimuth_rad: alt_deg.is_none().then(|| 1f64.to_radians()),
            sigma_azimuth_branch_rad: Some(1f64.to_radians()),
            azimuth_alt_rad: alt_deg.map(f64::to_radians),
            azimuth_decided_by: Some(if alt_deg.is_some() {
                BranchDecision::Undecided
            } else {
                BranchDecision::Gyro
            }),
            ..StationSolution::empty(n, md_m, Method::Lsq, &site)
        }
    }

    fn az(s: &StationSolution) -> f64 {
        s.azimuth_rad.unwrap().to_degrees()
    }

    #[test]
    fn neighbours_decide_the_branch_and_say_so() {
        // The gyro picked the mirror (60 of 120); the stations around head 115-125.
        let mut s = vec![
            station(1, 100.0, 115.0, None),
            station(2, 130.0, 60.0, Some(120.0)),
            station(3, 160.0, 125.0, None),
        ];
        decide_branches(&mut s, None, 3.0);
        assert!((az(&s[1]) - 120.0).abs() < 1e-9);
        assert!((s[1].azimuth_alt_rad.unwrap().to_degrees() - 60.0).abs() < 1e-9);
        assert_eq!(s[1].azimuth_decided_by, Some(BranchDecision::Continuity));
        // Decided, it has its branch's sigma back.
        assert_eq!(s[1].sigma_azimuth_rad, s[1].sigma_azimuth_branch_rad);
    }

    #[test]
    fn a_hint_decides_only_without_neighbours_and_close_branches_stay_undecided() {
        let mut s = vec![station(1, 100.0, 100.0, Some(80.0))];
        decide_branches(&mut s, Some(85f64.to_radians()), 3.0);
        // 85 is 15 deg from 100 and 5 from 80: 10 deg apart, more than 3 sigma (3 deg).
        assert!((az(&s[0]) - 80.0).abs() < 1e-9);
        assert_eq!(s[0].azimuth_decided_by, Some(BranchDecision::Hint));
        let mut s = vec![station(1, 100.0, 100.0, Some(80.0))];
        decide_branches(&mut s, Some(89f64.to_radians()), 3.0);
        // 89 is 11 from 100 and 9 from 80: 2 deg apart, within 3 sigma: undecided.
        assert_eq!(s[0].azimuth_decided_by, Some(BranchDecision::Undecided));
        assert!((az(&s[0]) - 100.0).abs() < 1e-9);
        let mut s = vec![station(1, 100.0, 100.0, Some(80.0))];
        decide_branches(&mut s, None, 3.0);
        assert_eq!(s[0].azimuth_decided_by, Some(BranchDecision::Undecided));
        assert_eq!(s[0].sigma_azimuth_rad, None, "an undecided station has no sigma");
    }

    #[test]
    fn interpolation_wraps_through_north() {
        let mut s = vec![
            station(1, 100.0, 350.0, None),
            station(2, 150.0, 190.0, Some(10.0)),
            station(3, 200.0, 20.0, None),
        ];
        decide_branches(&mut s, None, 3.0);
        assert!((az(&s[1]) - 10.0).abs() < 1e-9);
    }
}
