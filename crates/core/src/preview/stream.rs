//! The streaming inverse: a fixed kernel on the preview buffer plus the stable recursion.

use nalgebra::DMatrix;

use super::PreviewError;
use crate::linalg::Split;
use crate::plants::linear::{DiscreteOptions, DiscretePlant, LinearError};

/// The longest preview supported, in samples (1e6).
pub const MAX_PREVIEW: usize = 1_000_000;

/// The stable inverse of a [`DiscretePlant`] with a finite preview of `N` samples, fed one
/// reference sample at a time.
///
/// With `w[k] = (y[k], .., y[k + d])` and the zero dynamics in modal coordinates
/// `z_s[k+1] = L_s z_s[k] + F_s w[k]` (stable) and `z_u[k+1] = L_u z_u[k] + F_u w[k]`
/// (unstable), the input is
///
/// ```text
/// u[k] = sum_{i=0..N} h_i y[k + i] + c_s . z_s[k]
/// ```
///
/// where the kernel `h` holds the feedthrough `u_xi . xi + y[k + d] / g` and the unstable part
/// `c_u . z_u[k]`, `z_u[k] = -sum_{j >= 0} L_u^{-(j+1)} F_u w[k + j]` with the reference held
/// at `y[k + N]` beyond the preview (the geometric tail summed exactly by `(L_u - I)^{-1}`).
/// The weights `c_u L_u^{-(j+1)}` are built by repeated products with `L_u^{-1}`, which
/// contracts: no forward recursion through the unstable modes amplifies round-off. The stable
/// modes start at rest at the first sample (the reference held at its first value before).
///
/// ```
/// use stinv::plants::linear::DiscretePlant;
/// use stinv::preview::PreviewInverse;
///
/// // (z - 2) / (z^2 - 1.3 z + 0.4): a zero at z = 2, delay 1.
/// let plant = DiscretePlant::from_tf(&[1.0, -2.0], &[1.0, -1.3, 0.4], 0.01)?;
/// let mut inv = PreviewInverse::new(&plant, 20)?;
/// assert_eq!(inv.push(0.0)?, None); // the buffer fills for 20 samples
/// for _ in 0..19 {
///     assert_eq!(inv.push(1.0)?, None);
/// }
/// let u0 = inv.push(1.0)?; // u[0], now that y[0..=20] is known
/// assert!(u0.is_some());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct PreviewInverse {
    preview: usize,
    delay: usize,
    /// `h` (`N + 1`).
    kernel: Vec<f64>,
    /// `L_s` row-major (`n_s x n_s`).
    ls: Vec<f64>,
    /// `F_s` row-major (`n_s x (d + 1)`).
    fs: Vec<f64>,
    /// `c_s` (`n_s`).
    cs: Vec<f64>,
    /// `z_s` at rest at the output 1 (`n_s`).
    rest_s: Vec<f64>,
    /// `z_s[k]` of the next input due.
    zs: Vec<f64>,
    /// Scratch for the stable update.
    next: Vec<f64>,
    /// The last `N + 1` samples, stored twice (`2 (N + 1)`) so the window is contiguous.
    buf: Vec<f64>,
    /// Samples pushed since the last reset.
    pushed: u64,
}

impl PreviewInverse {
    /// The preview inverse of `plant` with `preview` samples of preview (`N >= d`).
    ///
    /// # Errors
    /// [`PreviewError::TooShort`] for `preview < d`; [`PreviewError::TooLong`] beyond
    /// [`MAX_PREVIEW`]; [`PreviewError::Plant`] for a zero on (or within `1e-8` of) the unit
    /// circle or a zero at `z = 1`.
    pub fn new(plant: &DiscretePlant, preview: usize) -> Result<Self, PreviewError> {
        Self::with_hyperbolicity_tol(plant, preview, DiscreteOptions::default().hyperbolicity_tol)
    }

    /// [`new`](Self::new) with the distance from the unit circle within which a zero counts as
    /// on it (`hyperbolicity_tol` of [`DiscreteOptions`]; `[solver] hyperbolicity_tol` of a
    /// configuration), so that the stream and the offline inverse split the zeros alike.
    ///
    /// # Errors
    /// As [`new`](Self::new), with this tolerance; [`PreviewError::Plant`] for an invalid one.
    pub fn with_hyperbolicity_tol(
        plant: &DiscretePlant,
        preview: usize,
        hyperbolicity_tol: f64,
    ) -> Result<Self, PreviewError> {
        DiscreteOptions {
            hyperbolicity_tol,
            ..DiscreteOptions::default()
        }
        .validate()?;
        let nf = plant.normal_form();
        let d = nf.r;
        if preview < d {
            return Err(PreviewError::TooShort { preview, delay: d });
        }
        if preview > MAX_PREVIEW {
            return Err(PreviewError::TooLong {
                preview: preview as u64,
                max: MAX_PREVIEW,
            });
        }
        let m = nf.m();
        let w = preview + 1;
        let mut kernel = vec![0.0; w];
        let (input, rb) = nf.sample_coefficients();
        for (l, v) in input.iter().enumerate() {
            kernel[l] += v;
        }
        let mut out = Self {
            preview,
            delay: d,
            kernel,
            ls: Vec::new(),
            fs: Vec::new(),
            cs: Vec::new(),
            rest_s: Vec::new(),
            zs: Vec::new(),
            next: Vec::new(),
            buf: vec![0.0; 2 * w],
            pushed: 0,
        };
        if m == 0 {
            return Ok(out);
        }
        let split = Split::discrete(&nf.q, hyperbolicity_tol).map_err(LinearError::Split)?;
        let ns = split.n_stable;
        let nu = m - ns;
        // F = T^{-1} [R | b] (m x (d + 1)).
        let f = &split.t_inv * rb;
        // u = .. + u_eta . eta = .. + (T^T u_eta) . z.
        let c = split.t.tr_mul(&nf.u_eta);
        let rest = &split.t_inv * nf.equilibrium(1.0, true)?;
        out.ls = row_major(&split.stable_block());
        out.fs = (0..ns)
            .flat_map(|i| (0..=d).map(move |k| (i, k)))
            .map(|(i, k)| f[(i, k)])
            .collect();
        out.cs = c.rows(0, ns).iter().copied().collect();
        out.rest_s = rest.rows(0, ns).iter().copied().collect();
        out.zs = vec![0.0; ns];
        out.next = vec![0.0; ns];
        if nu > 0 {
            let lu = split.unstable_block();
            let lu_inv_t = lu
                .clone()
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: true })?
                .transpose();
            let tail = (lu - DMatrix::identity(nu, nu))
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: true })?;
            let fu = f.rows(ns, nu).into_owned();
            // p[j + 1] = c_u^T L_u^{-(j+1)} for j = -1..N-1 (row vectors, as columns).
            let mut p = DMatrix::<f64>::zeros(nu, w);
            p.set_column(0, &c.rows(ns, nu));
            for j in 1..w {
                let col = &lu_inv_t * p.column(j - 1);
                p.set_column(j, &col);
            }
            // h_i -= sum_l p_{i-l} . F_u[:, l] for i < N (p_{i-l} is column i - l + 1).
            for i in 0..preview {
                for l in 0..=d.min(i) {
                    out.kernel[i] -= p.column(i - l + 1).dot(&fu.column(l));
                }
            }
            // h_N -= sum_l p_{N-l-1} (L_u - I)^{-1} F_u[:, l] (the held tail, j >= N - l).
            for l in 0..=d {
                let q = tail.tr_mul(&p.column(preview - l));
                out.kernel[preview] -= q.dot(&fu.column(l));
            }
        }
        Ok(out)
    }

    /// The preview `N`, in samples.
    pub fn preview(&self) -> usize {
        self.preview
    }

    /// The latency of [`push`](Self::push), in samples: the input returned with `y[k]` is
    /// `u[k - N]` (the preview itself).
    pub fn latency(&self) -> usize {
        self.preview
    }

    /// The plant's delay `d`.
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// The kernel `h` on `(y[k], .., y[k + N])` (feedthrough and unstable part).
    pub fn kernel(&self) -> &[f64] {
        &self.kernel
    }

    /// Samples pushed since the last reset.
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Forget the stream: the next sample pushed is `y[0]`.
    pub fn reset(&mut self) {
        self.pushed = 0;
    }

    /// Feed the next reference sample `y[k]`; returns `u[k - N]` once `N + 1` samples are in
    /// (`None` while the buffer fills). Never allocates; a fixed cost per sample.
    ///
    /// # Errors
    /// [`PreviewError::NonFinite`] naming the sample's index and value (the state is
    /// unchanged: the stream goes on with the next good sample as `y[k]`).
    pub fn push(&mut self, y: f64) -> Result<Option<f64>, PreviewError> {
        if !y.is_finite() {
            return Err(PreviewError::NonFinite {
                index: self.pushed,
                value: y,
            });
        }
        let w = self.preview + 1;
        if self.pushed == 0 {
            for (z, r) in self.zs.iter_mut().zip(&self.rest_s) {
                *z = r * y;
            }
        }
        let pos = (self.pushed % w as u64) as usize;
        self.buf[pos] = y;
        self.buf[pos + w] = y;
        self.pushed += 1;
        if self.pushed < w as u64 {
            return Ok(None);
        }
        // The window y[k..=k + N], k = pushed - w, starts at k mod w.
        let start = (self.pushed % w as u64) as usize;
        let window = &self.buf[start..start + w];
        let mut u = dot(&self.kernel, window);
        let ns = self.zs.len();
        if ns > 0 {
            u += dot(&self.cs, &self.zs);
            let d1 = self.delay + 1;
            let head = &window[..d1];
            for i in 0..ns {
                let row = &self.ls[i * ns..(i + 1) * ns];
                self.next[i] = dot(row, &self.zs) + dot(&self.fs[i * d1..(i + 1) * d1], head);
            }
            std::mem::swap(&mut self.zs, &mut self.next);
        }
        Ok(Some(u))
    }

    /// The inputs for a whole reference, one per sample, the reference held at its first value
    /// before and its last value after (`N` more samples of it are pushed at the end). Resets
    /// before and after.
    ///
    /// # Errors
    /// [`PreviewError::NonFinite`] naming the first bad sample.
    pub fn run(&mut self, y: &[f64]) -> Result<Vec<f64>, PreviewError> {
        self.reset();
        let mut u = Vec::with_capacity(y.len());
        let Some(&last) = y.last() else {
            return Ok(u);
        };
        let held = std::iter::repeat_n(last, self.preview);
        for v in y.iter().copied().chain(held) {
            match self.push(v) {
                Ok(Some(uk)) => u.push(uk),
                Ok(None) => {}
                Err(e) => {
                    self.reset();
                    return Err(e);
                }
            }
        }
        self.reset();
        u.truncate(y.len());
        Ok(u)
    }
}

/// `a . b` over the shorter length, in four independent sums (vectorises).
#[inline]
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s += x * y;
    }
    s
}

/// The entries of `m`, row by row.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}
