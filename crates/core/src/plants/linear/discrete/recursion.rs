//! The recursions over the computed range in general sizes (one pass per concern: the modal
//! forcings, the stable modes forward, the unstable ones backward, the inputs) and the modal
//! coordinates of the zero dynamics.

use nalgebra::{DMatrix, DVector, Dyn};

use crate::linalg::split::Eigenvalue;
use crate::linalg::Split;

/// The recursion over the computed range: the samples `y`, the modal forcing rows, the modal
/// blocks and the rests at both ends.
pub(super) struct Recursion<'a> {
    /// `y[j]`, `j = 0 .. len + d - 1`.
    pub y: &'a [f64],
    /// The samples of the computed range.
    pub len: usize,
    /// `d + 1`.
    pub d1: usize,
    /// `F = T^{-1} [R | b]` on the samples' differences
    /// ([`LinearNormalForm::window_coefficients`](crate::plants::linear::LinearNormalForm::window_coefficients)),
    /// row-major `m x (d + 1)`.
    pub f_rows: &'a [f64],
    /// `L_s`, row-major.
    pub ls: &'a [f64],
    /// `L_u^{-1}`, row-major.
    pub lu_inv: &'a [f64],
    /// The stable modes at rest before the move.
    pub z0_s: &'a [f64],
    /// The unstable modes at rest after it.
    pub z1_u: &'a [f64],
    /// How the inputs are read off.
    pub coef: &'a InputCoefficients<'a>,
}

impl Recursion<'_> {
    /// `(zs, zu, u)` on the computed range: the fused kernel for the sizes it has, the general
    /// passes otherwise.
    pub fn run(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        self.fused().unwrap_or_else(|| self.general())
    }

    /// The general passes, any sizes.
    pub fn general(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (y, len, d1) = (self.y, self.len, self.d1);
        let ns = self.z0_s.len();
        let nu = self.z1_u.len();
        // The modal forcings first, in the slots the recursions will overwrite (independent
        // samples: this pass vectorises): g_s[j] in zs[j + 1], g_u[j] in zu[j].
        // Built by pushing in order (no zeroing pass): zs = (z0_s, g_s[0], g_s[1], ..),
        // zu = (g_u[0], g_u[1], .., z1_u).
        let mut zs = Vec::with_capacity(len * ns);
        let mut zu = Vec::with_capacity(len * nu);
        zs.extend_from_slice(self.z0_s);
        let (rows_s, rows_u) = self.f_rows.split_at(ns * d1);
        forcing_pass(y, len, d1, rows_s, rows_u, &mut zs, &mut zu);
        zu.extend_from_slice(self.z1_u);
        // Stable modes forward from the rest before the move: z[j+1] = L_s z[j] + g_s[j].
        if ns > 0 {
            forward(&mut zs, self.ls, ns);
        }
        // Unstable modes backward from the rest after it: z[j] = L_u^{-1} (z[j+1] - g_u[j]).
        if nu > 0 {
            backward(&mut zu, self.lu_inv, nu);
        }
        let u = self.coef.pass(y, len, d1, ns, nu, &zs, &zu);
        (zs, zu, u)
    }
}

/// The modal forcings `F_i . (y[j], y[j+1] - y[j], .., y[j + d] - y[j])` of every sample
/// `j < len - 1` (`d1 = d + 1`), the stable ones pushed onto `zs`, the unstable ones onto `zu`.
fn forcing_pass(
    y: &[f64],
    len: usize,
    d1: usize,
    rows_s: &[f64],
    rows_u: &[f64],
    zs: &mut Vec<f64>,
    zu: &mut Vec<f64>,
) {
    for window in y.windows(d1).take(len - 1) {
        for row in rows_s.chunks_exact(d1) {
            zs.push(on_differences(row, window));
        }
        for row in rows_u.chunks_exact(d1) {
            zu.push(on_differences(row, window));
        }
    }
}

/// `c . (w[0], w[1] - w[0], .., w[d] - w[0])`: a window of samples on its differences, so that
/// at rest (every `w[k]` equal) only `c[0] w[0]` remains, exactly.
#[inline]
pub(super) fn on_differences(c: &[f64], w: &[f64]) -> f64 {
    let mut acc = c[0] * w[0];
    for (a, b) in c[1..].iter().zip(&w[1..]) {
        acc += a * (b - w[0]);
    }
    acc
}

/// `u = c . (y[j], y[j+1] - y[j], .., y[j + d] - y[j]) + ut_s . z_s[j] + ut_u . z_u[j]`, `c`
/// the input's window coefficients on the samples' differences
/// ([`LinearNormalForm::window_coefficients`](crate::plants::linear::LinearNormalForm::window_coefficients)).
pub(super) struct InputCoefficients<'a> {
    pub window: &'a [f64],
    pub ut_s: &'a [f64],
    pub ut_u: &'a [f64],
}

impl InputCoefficients<'_> {
    /// The inputs of every sample (`d1 = d + 1`, `ns` stable and `nu` unstable modes).
    #[allow(clippy::too_many_arguments)]
    pub fn pass(
        &self,
        y: &[f64],
        len: usize,
        d1: usize,
        ns: usize,
        nu: usize,
        zs: &[f64],
        zu: &[f64],
    ) -> Vec<f64> {
        y.windows(d1)
            .take(len)
            .enumerate()
            .map(|(j, w)| {
                let mut acc = on_differences(self.window, w);
                for (a, b) in self.ut_s.iter().zip(&zs[j * ns..(j + 1) * ns]) {
                    acc += a * b;
                }
                for (a, b) in self.ut_u.iter().zip(&zu[j * nu..(j + 1) * nu]) {
                    acc += a * b;
                }
                acc
            })
            .collect()
    }
}

/// `z[j+1] = L z[j] + g[j]` in place over `z` (blocks of `n`; `g[j]` is stored in block
/// `j + 1`, block 0 holds the start), `L` row-major `n x n`.
fn forward(z: &mut [f64], l: &[f64], n: usize) {
    let mut cur = z[..n].to_vec();
    let mut next = vec![0.0; n];
    for chunk in z.chunks_exact_mut(n).skip(1) {
        for (i, out) in next.iter_mut().enumerate() {
            let row = &l[i * n..(i + 1) * n];
            *out = row
                .iter()
                .zip(&cur)
                .fold(chunk[i], |acc, (a, b)| acc + a * b);
        }
        chunk.copy_from_slice(&next);
        std::mem::swap(&mut cur, &mut next);
    }
}

/// `z[j] = L^{-1} (z[j+1] - g[j])` in place over `z`, from the last block back (`g[j]` is
/// stored in block `j`, the last block holds the end), `L^{-1}` row-major `n x n`.
fn backward(z: &mut [f64], l_inv: &[f64], n: usize) {
    let len = z.len() / n;
    let mut cur = z[(len - 1) * n..].to_vec();
    let mut diff = vec![0.0; n];
    for chunk in z.chunks_exact_mut(n).rev().skip(1) {
        for (dv, (c, g)) in diff.iter_mut().zip(cur.iter().zip(chunk.iter())) {
            *dv = c - g;
        }
        for (i, out) in chunk.iter_mut().enumerate() {
            let row = &l_inv[i * n..(i + 1) * n];
            *out = row.iter().zip(&diff).map(|(a, b)| a * b).sum();
        }
        cur.copy_from_slice(chunk);
    }
}

/// `L^p v` by repeated squaring (`O(log p)` products; `L` contracting, so the powers decay
/// instead of overflowing).
pub(super) fn power_times(l: &DMatrix<f64>, mut p: u64, mut v: DVector<f64>) -> DVector<f64> {
    let mut sq = l.clone();
    while p > 0 {
        if p & 1 == 1 {
            v = &sq * v;
        }
        p >>= 1;
        if p > 0 {
            sq = &sq * &sq;
        }
        if v.amax() == 0.0 {
            break;
        }
    }
    v
}

/// The entries of `m`, row by row.
pub(super) fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect()
}

/// The modal coordinates of the zero dynamics: `eta = T z`, `z = (z_s, z_u)`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Modes {
    pub ns: usize,
    pub t: DMatrix<f64>,
    pub t_inv: DMatrix<f64>,
    pub ls: DMatrix<f64>,
    pub lu_inv: DMatrix<f64>,
    /// The largest `|z|` of the stable zeros.
    pub stable_radius: Option<f64>,
    /// The smallest `|z|` of the unstable zeros.
    pub unstable_radius: Option<f64>,
}

impl Modes {
    pub fn new(split: Option<&Split<Dyn>>, m: usize) -> Self {
        let Some(s) = split else {
            return Self {
                ns: 0,
                t: DMatrix::zeros(0, 0),
                t_inv: DMatrix::zeros(0, 0),
                ls: DMatrix::zeros(0, 0),
                lu_inv: DMatrix::zeros(0, 0),
                stable_radius: None,
                unstable_radius: None,
            };
        };
        let ns = s.n_stable;
        // |z| > 1 for every eigenvalue: the block is invertible.
        let lu_inv = s
            .unstable_block()
            .try_inverse()
            .unwrap_or_else(|| DMatrix::zeros(m - ns, m - ns));
        let radius = |e: &Eigenvalue| e.re.hypot(e.im);
        Self {
            ns,
            t: s.t.clone(),
            t_inv: s.t_inv.clone(),
            ls: s.stable_block(),
            lu_inv,
            stable_radius: s.eigenvalues[..ns].iter().map(radius).reduce(f64::max),
            unstable_radius: s.eigenvalues[ns..].iter().map(radius).reduce(f64::min),
        }
    }

    pub fn to_modal(&self, eta: &DVector<f64>) -> DVector<f64> {
        &self.t_inv * eta
    }
}
