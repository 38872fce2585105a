//! Anderson mixing of a fixed-point iteration `x_{k+1} = G(x_k)`, shared by the sweeps and the
//! spectral method: the next input is the combination `sum_j alpha_j g_j` of the last outputs
//! `g_j = G(x_j)` (at most `depth + 1` of them) that minimises the linearised residual
//! `|| sum_j alpha_j f_j ||_2`, `f_j = g_j - x_j`; depth 0 is plain Picard iteration.
//!
//! [`Mixer`] keeps the outputs and their residuals and gives the coefficients
//! ([`anderson_coefficients`]); [`Mixture`] reads a combination of the sweeps' dense halves as
//! one half (the source of the next sweep).

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OVector, U1};

use super::solution::Half;

/// Grid times used by the Anderson least-squares problem.
const ANDERSON_POINTS: usize = 500;

/// Stride of the Anderson points on a check grid of `times` points: at most
/// [`ANDERSON_POINTS`] of them, evenly strided.
pub(crate) fn anderson_stride(times: usize) -> usize {
    times.div_ceil(ANDERSON_POINTS).max(1)
}

/// The memory of an Anderson mixer: the last outputs `g_j` (newest last) with their residuals
/// `f_j`, at most `depth + 1`.
#[derive(Debug)]
pub(crate) struct Mixer<T> {
    depth: usize,
    outputs: Vec<T>,
    residuals: Vec<Vec<f64>>,
}

impl<T> Mixer<T> {
    /// An empty mixer of depth `depth`.
    pub(crate) fn new(depth: usize) -> Self {
        Self {
            depth,
            outputs: Vec::new(),
            residuals: Vec::new(),
        }
    }

    /// Forget every output (the linear model failed, or the iteration starts over); each
    /// dropped output goes to `recycle`, oldest first.
    pub(crate) fn clear(&mut self, recycle: impl FnMut(T)) {
        self.outputs.drain(..).for_each(recycle);
        self.residuals.clear();
    }

    /// Add the output `g_k` with its residual `f_k` (the oldest beyond `depth + 1` go to
    /// `recycle`) and return the coefficients of the next input over [`Mixer::outputs`].
    pub(crate) fn push(
        &mut self,
        output: T,
        residual: Vec<f64>,
        mut recycle: impl FnMut(T),
    ) -> Vec<f64> {
        self.outputs.push(output);
        self.residuals.push(residual);
        while self.outputs.len() > self.depth + 1 {
            recycle(self.outputs.remove(0));
            self.residuals.remove(0);
        }
        anderson_coefficients(&self.residuals)
    }

    /// The outputs kept, oldest first.
    pub(crate) fn outputs(&self) -> &[T] {
        &self.outputs
    }

    /// The newest output, taken out.
    pub(crate) fn pop(&mut self) -> Option<T> {
        self.residuals.pop();
        self.outputs.pop()
    }
}

/// Anderson coefficients `alpha` (summing to one) over the stored outputs, from their residuals
/// `f_j` (oldest first, at the Anderson points): `x_{k+1} = sum_j alpha_j g_j` with `alpha`
/// minimising `|| sum_j alpha_j f_j ||_2`. One residual gives plain Picard (`alpha = [1]`).
///
/// The least-squares problem has `m - 1` unknowns and smooth residuals, so it is formed on at most
/// [`ANDERSON_POINTS`] grid times (see [`anderson_stride`]) rather than on the whole check grid.
pub(crate) fn anderson_coefficients(picked: &[Vec<f64>]) -> Vec<f64> {
    let m = picked.len();
    if m <= 1 {
        return vec![1.0; m];
    }
    // Scale-free: the residuals of a tiny move (1e-150) would under-flow in the normal
    // equations' products, so everything is divided by the largest residual first.
    // The scale is a power of two, so that the division is exact: the coefficients of a move
    // of ordinary size are bit-identical to the unscaled ones.
    let largest = picked
        .iter()
        .flat_map(|f| f.iter())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let scale = 2f64.powi(largest.log2().floor().clamp(-1000.0, 1000.0) as i32);
    if !(largest.is_finite() && largest > 0.0 && scale > 0.0) {
        let mut alpha = vec![0.0; m];
        alpha[m - 1] = 1.0;
        return alpha;
    }
    let last: Vec<f64> = picked[m - 1].iter().map(|v| v / scale).collect();
    // Differences d_i = f_{i+1} - f_i; minimise ||f_k - D gamma||.
    let n = m - 1;
    let d: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            picked[i + 1]
                .iter()
                .zip(&picked[i])
                .map(|(a, b)| (a - b) / scale)
                .collect()
        })
        .collect();
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DVector::<f64>::zeros(n);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = d[i].iter().zip(&d[j]).map(|(x, y)| x * y).sum();
        }
        b[i] = d[i].iter().zip(&last).map(|(x, y)| x * y).sum();
    }
    let reg = 1e-12
        * (0..n)
            .map(|i| a[(i, i)])
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
    for i in 0..n {
        a[(i, i)] += reg;
    }
    let Some(gamma) = a.lu().solve(&b).filter(|g| g.iter().all(|v| v.is_finite())) else {
        let mut alpha = vec![0.0; m];
        alpha[m - 1] = 1.0;
        return alpha;
    };
    // x = g_k - sum_i gamma_i (g_{i+1} - g_i).
    let mut alpha = vec![0.0; m];
    alpha[m - 1] = 1.0;
    for i in 0..n {
        alpha[i + 1] -= gamma[i];
        alpha[i] += gamma[i];
    }
    alpha
}

/// A linear combination of sweep results, read like one half: the source of a sweep (one term
/// for plain Picard, several for Anderson mixing).
pub(crate) struct Mixture<'a, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// `(coefficient, half, cursor)` per term.
    pub(crate) terms: Vec<(f64, &'a Half<D>, usize)>,
    /// The dimension of the halves.
    pub(crate) dim: D,
}

impl<'a, D: Dim> Mixture<'a, D>
where
    DefaultAllocator: Allocator<D>,
{
    /// `half` itself.
    pub(crate) fn single(half: &'a Half<D>) -> Self {
        Self {
            terms: vec![(1.0, half, 0)],
            dim: half.outside.shape_generic().0,
        }
    }

    /// The combination at `t` (each term's cursor moved there).
    #[inline]
    pub(crate) fn at(&mut self, t: f64) -> OVector<f64, D> {
        match self.terms.as_mut_slice() {
            [(c, half, hint)] if *c == 1.0 => half.at(t, hint),
            terms => {
                let mut acc = OVector::<f64, D>::zeros_generic(self.dim, U1);
                for (c, half, hint) in terms.iter_mut() {
                    acc += half.at(t, hint) * *c;
                }
                acc
            }
        }
    }
}
