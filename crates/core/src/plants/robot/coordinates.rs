//! The linear coordinate change (11)-(14) and its inverse (21).

use nalgebra::{SMatrix, SVector};

use super::{NW, NX};

/// A plant state in normal-form coordinates: `(y, y', eta, eta')`, equation (11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalCoordinates {
    /// Output `y = theta_l - theta_p`.
    pub y: f64,
    /// Its derivative `y'`, equation (9).
    pub dy: f64,
    /// Internal state `w = (eta, eta')`, `eta = (x_p, y_p, theta_l - theta_r, theta_p)`.
    pub w: SVector<f64, NW>,
}

/// The 10x10 transformation matrix `M_phi` of (12), built from (13) and (14).
pub fn m_phi() -> SMatrix<f64, NX, NX> {
    let m1: [f64; 5] = [0.0, 0.0, 1.0, 0.0, -1.0];
    let m2: [[f64; 5]; 4] = [
        [1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, -1.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
    ];
    let mut m = SMatrix::<f64, NX, NX>::zeros();
    for j in 0..5 {
        m[(0, j)] = m1[j];
        m[(1, 5 + j)] = m1[j];
        for i in 0..4 {
            m[(2 + i, j)] = m2[i][j];
            m[(6 + i, 5 + j)] = m2[i][j];
        }
    }
    m
}

/// `(psi, psi') -> (y, y', eta, eta')`, equation (11).
#[inline]
pub fn to_normal(x: &SVector<f64, NX>) -> NormalCoordinates {
    let (xp, yp, tl, tr, tp) = (x[0], x[1], x[2], x[3], x[4]);
    let (dxp, dyp, dtl, dtr, dtp) = (x[5], x[6], x[7], x[8], x[9]);
    NormalCoordinates {
        y: tl - tp,
        dy: dtl - dtp,
        w: SVector::<f64, NW>::from([xp, yp, tl - tr, tp, dxp, dyp, dtl - dtr, dtp]),
    }
}

/// `(y, y', eta, eta') -> (psi, psi')`, equation (21).
#[inline]
pub fn from_normal(y: f64, dy: f64, w: &SVector<f64, NW>) -> SVector<f64, NX> {
    let tp = w[3];
    let tl = tp + y;
    let dtp = w[7];
    let dtl = dtp + dy;
    SVector::<f64, NX>::from([
        w[0],
        w[1],
        tl,
        tl - w[2],
        tp,
        w[4],
        w[5],
        dtl,
        dtl - w[6],
        dtp,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_normal_is_the_inverse_of_m_phi() {
        let m = m_phi();
        let inv = m.try_inverse().expect("M_phi is invertible");
        let x = SVector::<f64, NX>::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
        let z = m * x;
        let n = to_normal(&x);
        assert!((n.y - z[0]).abs() < 1e-15 && (n.dy - z[1]).abs() < 1e-15);
        for i in 0..4 {
            assert!((n.w[i] - z[2 + i]).abs() < 1e-15);
            assert!((n.w[4 + i] - z[6 + i]).abs() < 1e-15);
        }
        let back = from_normal(n.y, n.dy, &n.w);
        assert!((back - x).amax() < 1e-15);
        assert!((inv * z - back).amax() < 1e-14);
    }
}
