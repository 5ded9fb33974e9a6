//! The gyro reading model shared by the solvers, and the two tests made on it: which of
//! the two azimuth branches the readings decide, and whether the readings fit the model.
//!
//! # The model
//! With the attitude of the frame at position 1 (`g_from_f1`, F1 -> ENU), the gyro at
//! position k (axis `a_k = Rz(d_k) a` in F1, `d_k` the frame angle relative to position 1)
//! reads `w_k = a_k . (g_from_f1^T Omega_ENU) + dw0 + dw1 (t_k - t_1) + noise`. The bias and
//! drift enter linearly: every comparison below is made on the readings with their fit by
//! the constant and the time (the drift basis) projected out, as the least-squares solver
//! does (`lsq.rs`).
//!
//! # The branch test
//! A gyro in the cross-section sees the earth rate's component along the hole only through
//! `cos(theta)`: exactly horizontal it cannot tell the azimuth A from its mirror 180 deg - A,
//! and near horizontal the two are told apart by a small part of the readings. With the
//! projected readings y and the projected predictions m_c (the answer) and m_a (the other
//! branch: the second minimum of the least-squares misfit, or the mirror attitude), the
//! misfits are `S = |y - m|^2` and
//!
//! `t = (S_a - S_c) / (2 |m_a - m_c|)`
//!
//! is the signed distance of y from the plane half-way between the two predictions,
//! positive on the answer's side. Its sigma `s_t` is propagated with every other output
//! (`sigma.rs`). The branch is decided when the likelihood-ratio statistic
//! `z^2 = 2 |m_a - m_c| t / s_t^2` exceeds `k_b^2`: in the one direction that separates the
//! branches, with noise of sigma s_t, the wrong branch is then chosen and called decided
//! with probability at most `Phi(-k_b)` whatever the separation (the bound
//! `(D^2 + k_b^2) / (2 D) >= k_b` in units of s_t, D the separation). A wrong branch is a
//! gross error (tens of degrees), so `k_b` is one sigma more than the QC's k
//! ([`BRANCH_EXTRA_SIGMAS`]): 4 by default, `Phi(-4) = 3e-5` a station.
//!
//! # The misfit test
//! The least-squares answer leaves residuals in the `n - 3` directions that neither the
//! heading nor the bias and drift can explain (`n - 2` without times). Their covariance
//! under the specification is propagated like the answer's (`sigma.rs`), and
//! `chi2 = r^T C^-1 r` over those directions is tested against the chi-square distribution:
//! a station whose positions do not fit the model (a nonlinear drift, a bump, a slipped
//! frame, an error the specification does not declare) fails `misfit`.

use super::{relative_frame_angles, CompassOptions};
use crate::core::earth::{Site, EARTH_RATE_RPS};
use crate::core::frames::{f_from_g, rz_active};
use crate::core::sample::PositionMean;
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, SVector, Vector3};

/// The floor of a residual's sigma in the misfit test, as a fraction of the earth rate:
/// an error-free specification must not fail every station on rounding (the QC tolerances
/// of the compass have the same kind of floor).
const MISFIT_FLOOR_OF_EARTH_RATE: f64 = 1e-3;

/// The branch test asks this many sigmas more than the QC's k (module doc).
pub const BRANCH_EXTRA_SIGMAS: f64 = 1.0;

/// The constant and the scaled time of each position, whose fit is projected out of the
/// readings (the bias and the linear drift).
#[derive(Debug, Clone)]
pub(crate) struct DriftBasis {
    /// `(t_k - t_1) / span`, or 0 where the drift is not observable.
    tau: Vec<f64>,
    /// False where the positions have no spread of times (a summary without times): the
    /// drift is then pinned to 0.
    pub with_drift: bool,
    /// Largest `|t_k - t_1|`, s (1 where there is no drift).
    pub span_s: f64,
}

impl DriftBasis {
    pub fn new(positions: &[PositionMean]) -> Self {
        let t1 = positions.first().map_or(0.0, |p| p.t_s);
        let dt: Vec<f64> = positions.iter().map(|p| p.t_s - t1).collect();
        let span = dt.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // Times are scaled by their span so that the normal equations stay well conditioned.
        let with_drift = span > 1e-9;
        DriftBasis {
            tau: dt.iter().map(|x| if with_drift { x / span } else { 0.0 }).collect(),
            with_drift,
            span_s: if with_drift { span } else { 1.0 },
        }
    }

    /// The basis row of position k: `[1, tau_k]`.
    pub fn row(&self, k: usize) -> [f64; 2] {
        [1.0, self.tau[k]]
    }

    /// The number of parameters the basis fits (2, or 1 without drift).
    pub fn parameters(&self) -> usize {
        if self.with_drift {
            2
        } else {
            1
        }
    }

    /// `v` less its least-squares fit by the basis.
    pub fn project(&self, v: &[f64]) -> Vec<f64> {
        match normal_solve::<2>(v.len(), self.with_drift, |k| (self.row(k), v[k])) {
            Some(c) => (0..v.len())
                .map(|k| {
                    let [one, t] = self.row(k);
                    v[k] - c[0] * one - c[1] * t
                })
                .collect(),
            None => v.to_vec(),
        }
    }
}

/// Solves the least-squares problem with rows `row(k) = (a_k, b_k)`, `k < rows`, by its
/// normal equations (N unknowns, Cholesky). The last unknown is the drift; without one
/// it is pinned to 0. The callers scale every column to order 1, which keeps the normal
/// equations as well conditioned as the problem itself. None when singular.
pub(crate) fn normal_solve<const N: usize>(
    rows: usize,
    with_drift: bool,
    row: impl Fn(usize) -> ([f64; N], f64),
) -> Option<SVector<f64, N>> {
    let mut ata = SMatrix::<f64, N, N>::zeros();
    let mut atb = SVector::<f64, N>::zeros();
    for k in 0..rows {
        let (a, b) = row(k);
        let a = SVector::<f64, N>::from(a);
        ata += a * a.transpose();
        atb += a * b;
    }
    if !with_drift {
        ata[(N - 1, N - 1)] = 1.0;
        atb[N - 1] = 0.0;
    }
    ata.cholesky().map(|c| c.solve(&atb))
}

/// The gyro axis of each position in F1 (`Rz(d_k) a`).
pub(crate) fn axes_in_f1(positions: &[PositionMean], opts: &CompassOptions) -> Vec<Vector3<f64>> {
    relative_frame_angles(positions)
        .into_iter()
        .map(|d| rz_active(d) * opts.gyro_axis)
        .collect()
}

/// The earth rate each position's gyro sees with the attitude `g_from_f1`, rad/s.
pub(crate) fn predicted_rates(axes: &[Vector3<f64>], site: &Site, g_from_f1: &Matrix3<f64>) -> Vec<f64> {
    let omega_f1 = g_from_f1.transpose() * site.earth_rate_enu_rps();
    axes.iter().map(|a| a.dot(&omega_f1)).collect()
}

/// The attitude with the azimuth mirrored (A -> 180 deg - A) at the same inclination and
/// toolface: the answer a gyro in the cross-section of a horizontal hole cannot tell from A.
pub(crate) fn mirror(inclination_rad: f64, azimuth_rad: f64, toolface_rad: f64) -> Matrix3<f64> {
    f_from_g(std::f64::consts::PI - azimuth_rad, inclination_rad, toolface_rad).transpose()
}

/// The branch test's quantities for one answer and its competitor (module doc), rad/s:
/// `margin` t and `separation` |m_a - m_c|. The margin is 0 where the two predictions
/// coincide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Branch {
    pub margin_rps: f64,
    pub separation_rps: f64,
}

/// The branch test of the answer `chosen` against `alternative` (module doc).
pub(crate) fn branch(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    chosen: &Matrix3<f64>,
    alternative: &Matrix3<f64>,
) -> Branch {
    let axes = axes_in_f1(positions, opts);
    let basis = DriftBasis::new(positions);
    let y = basis.project(&positions.iter().map(|p| p.gyro_rps).collect::<Vec<_>>());
    let mc = basis.project(&predicted_rates(&axes, site, chosen));
    let ma = basis.project(&predicted_rates(&axes, site, alternative));
    let sq = |m: &[f64]| y.iter().zip(m).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
    let separation = mc.iter().zip(&ma).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    let margin = if separation > 0.0 {
        (sq(&ma) - sq(&mc)) / (2.0 * separation)
    } else {
        0.0
    };
    Branch {
        margin_rps: margin,
        separation_rps: separation,
    }
}

/// The likelihood-ratio statistic of the branch test as a signed number of sigmas:
/// `sign(t) sqrt(2 |m_a - m_c| |t|) / s_t` (module doc). The branch is decided when it
/// exceeds the QC's k. NaN where the margin's sigma is not finite.
pub fn branch_z(margin_rps: f64, separation_rps: f64, sigma_margin_rps: f64) -> f64 {
    if !sigma_margin_rps.is_finite() {
        return f64::NAN;
    }
    let s = sigma_margin_rps.max(f64::MIN_POSITIVE);
    margin_rps.signum() * (2.0 * separation_rps * margin_rps.abs()).sqrt() / s
}

/// The projected gyro residuals of an attitude (the bias and drift refitted), rad/s.
pub(crate) fn residuals(
    positions: &[PositionMean],
    site: &Site,
    opts: &CompassOptions,
    g_from_f1: &Matrix3<f64>,
) -> Vec<f64> {
    let axes = axes_in_f1(positions, opts);
    let basis = DriftBasis::new(positions);
    let pred = predicted_rates(&axes, site, g_from_f1);
    let r: Vec<f64> = positions.iter().zip(&pred).map(|(p, m)| p.gyro_rps - m).collect();
    basis.project(&r)
}

/// The outcome of the misfit test: the chi-square statistic, its degrees of freedom and
/// the probability of a statistic at least this large under the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Misfit {
    pub chi2: f64,
    pub dof: usize,
    pub p_value: f64,
}

/// The misfit test of a least-squares answer (module doc). `residuals` are the answer's
/// projected residuals, `jacobian` their change under +1 sigma of each error component
/// (one column each). None where no direction is left for a test (four positions without
/// times, or fewer).
pub(crate) fn misfit(
    positions: &[PositionMean],
    opts: &CompassOptions,
    g_from_f1: &Matrix3<f64>,
    residuals: &[f64],
    jacobian: &[Vec<f64>],
) -> Option<Misfit> {
    let n = positions.len();
    let axes = axes_in_f1(positions, opts);
    let basis = DriftBasis::new(positions);
    // The directions the fit explains: the drift basis and the change of the prediction
    // with the heading (north turned about up: dN = u x N).
    let up = g_from_f1.row(2).transpose();
    let north = g_from_f1.row(1).transpose();
    let d_north = up.cross(&north);
    let tangent: Vec<f64> = axes.iter().map(|a| a.dot(&d_north)).collect();
    let fitted = basis.parameters() + 1;
    if n <= fitted {
        return None;
    }
    let mut b = DMatrix::<f64>::zeros(n, fitted);
    for k in 0..n {
        let [one, t] = basis.row(k);
        b[(k, 0)] = one;
        if basis.with_drift {
            b[(k, 1)] = t;
        }
        b[(k, fitted - 1)] = tangent[k];
    }
    // The projector onto what the fit leaves, and an orthonormal basis Q of it.
    let btb = b.transpose() * &b;
    let inv = btb.try_inverse()?;
    let proj = DMatrix::<f64>::identity(n, n) - &b * inv * b.transpose();
    let eig = proj.symmetric_eigen();
    let keep: Vec<usize> = (0..n).filter(|&i| eig.eigenvalues[i] > 0.5).collect();
    let dof = keep.len();
    if dof == 0 {
        return None;
    }
    let q = DMatrix::from_fn(n, dof, |r, c| eig.eigenvectors[(r, keep[c])]);
    let floor = MISFIT_FLOOR_OF_EARTH_RATE * EARTH_RATE_RPS;
    let mut cov = DMatrix::<f64>::identity(dof, dof) * floor * floor;
    for col in jacobian {
        let j = q.transpose() * DVector::from_column_slice(col);
        cov += &j * j.transpose();
    }
    let r = q.transpose() * DVector::from_column_slice(residuals);
    let chi2 = (r.transpose() * cov.cholesky()?.inverse() * &r)[(0, 0)];
    if !chi2.is_finite() {
        return None;
    }
    let p_value = 1.0 - crate::core::allan::edf::gamma_p(dof as f64 / 2.0, chi2 / 2.0);
    Some(Misfit { chi2, dof, p_value })
}
