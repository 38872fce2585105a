//! The dense output of the spectral method: a piecewise Chebyshev interpolant, evaluated by
//! the barycentric formula (what a [`Half`](super::solution::Half) holds for
//! [`Method::Spectral`](super::options::Method::Spectral), without the solver).

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector};

use crate::linalg::chebyshev::interpolation_row;

/// The highest degree of the pieces' polynomials.
pub(crate) const MAX_DEGREE: usize = 32;

/// The dense output of the spectral method: on each piece `[e_k, e_{k+1}]` of the window the
/// polynomial through the nodal values (all components of `z`), evaluated by the barycentric
/// formula.
#[derive(Debug, Clone)]
pub(crate) struct ChebDense<D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    edges: Vec<f64>,
    points: Vec<f64>,
    weights: Vec<f64>,
    /// Piece-major: the value at node `j` of piece `k` is `values[k (n + 1) + j]`.
    values: Vec<OVector<f64, D>>,
}

impl<D: Dim> ChebDense<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// The interpolant on the pieces `[edges[k], edges[k + 1]]` through `values` (piece-major,
    /// `points.len()` per piece) at the Chebyshev-Lobatto `points` on `[-1, 1]` with their
    /// barycentric `weights` (at most `MAX_DEGREE + 1` points).
    pub(crate) fn new(
        edges: Vec<f64>,
        points: Vec<f64>,
        weights: Vec<f64>,
        values: Vec<OVector<f64, D>>,
    ) -> Self {
        debug_assert!(points.len() <= MAX_DEGREE + 1 && edges.len() >= 2);
        debug_assert_eq!(values.len(), (edges.len() - 1) * points.len());
        Self {
            edges,
            points,
            weights,
            values,
        }
    }

    /// Number of pieces.
    pub(crate) fn len(&self) -> usize {
        self.edges.len() - 1
    }

    /// The largest `|z_i|`, `i in range`, over the nodes.
    pub(crate) fn max_abs(&self, range: std::ops::Range<usize>) -> f64 {
        self.values.iter().fold(0.0f64, |m, z| {
            range.clone().fold(m, |m, i| m.max(z[i].abs()))
        })
    }

    /// `z(t)`, `None` outside the window; `hint` is the piece of the last lookup.
    #[inline]
    pub(crate) fn get_hint(&self, t: f64, hint: &mut usize) -> Option<OVector<f64, D>> {
        let pieces = self.len();
        if !(t >= self.edges[0] && t <= self.edges[pieces]) {
            return None;
        }
        let mut k = (*hint).min(pieces - 1);
        while k > 0 && t < self.edges[k] {
            k -= 1;
        }
        while k + 1 < pieces && t > self.edges[k + 1] {
            k += 1;
        }
        *hint = k;
        let (a, b) = (self.edges[k], self.edges[k + 1]);
        let x = ((2.0 * t - a - b) / (b - a)).clamp(-1.0, 1.0);
        let n1 = self.points.len();
        let values = &self.values[k * n1..(k + 1) * n1];
        let mut row = [0.0f64; MAX_DEGREE + 1];
        let row = &mut row[..n1];
        interpolation_row(x, &self.points, &self.weights, row);
        let mut out = values[0].clone() * row[0];
        for (v, &c) in values.iter().zip(row.iter()).skip(1) {
            out.axpy(c, v, 1.0);
        }
        Some(out)
    }
}
