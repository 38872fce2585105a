//! The streaming inverse of a square MIMO discrete plant: the SISO kernel's algebra with `m x m`
//! blocks.

use nalgebra::{DMatrix, DVector};

use super::stream::dot;
use super::{PreviewError, MAX_PREVIEW};
use crate::linalg::Split;
use crate::plants::linear::mimo::MimoPlant;
use crate::plants::linear::{DiscreteOptions, LinearError};

/// The stable inverse of a square discrete [`MimoPlant`] (`m` inputs, `m` outputs, one delay
/// `r_i` per output) with a finite preview of `N` samples, fed one reference sample (`m`
/// values) at a time.
///
/// With `w[k]` stacking each output's next `r_i + 1` samples `(y_i[k], .., y_i[k + r_i])` and
/// the zero dynamics in modal coordinates `z_s[k+1] = L_s z_s[k] + F_s w[k]` (stable) and
/// `z_u[k+1] = L_u z_u[k] + F_u w[k]` (unstable), the input is
///
/// ```text
/// u[k] = sum_{i=0..N} H_i y[k + i] + C_s z_s[k]
/// ```
///
/// with `H_i` `m x m` blocks holding the feedthrough `u_xi xi + D*^{-1} y^(r)` and the unstable
/// part `C_u z_u[k]`, `z_u[k] = -sum_{j >= 0} L_u^{-(j+1)} F_u w[k + j]`, the reference held at
/// `y[k + N]` beyond the preview (the geometric tail summed exactly by `(L_u - I)^{-1}`). The
/// weights `C_u L_u^{-(j+1)}` are built by repeated products with `L_u^{-1}`, which contracts:
/// no forward recursion through the unstable modes amplifies round-off. The stable modes start
/// at rest at the first sample (the reference held at its first value before).
///
/// After construction nothing allocates: [`push`](Self::push) returns a borrow of an internal
/// buffer of `m` inputs. Memory `O(m^2 N + m N + n_s (n_s + m (r_max + 1)))`; cost per sample
/// `m^2 (N + 1) + n_s (n_s + m (r_max + 2))` multiply-adds.
///
/// The SISO [`PreviewInverse`](super::PreviewInverse) is a separate struct (its scalar path is
/// kept as it is); this one with `m = 1` gives the same inputs.
///
/// ```
/// use stinv::plants::linear::mimo::{MimoPlant, MimoStateSpace};
/// use stinv::preview::MimoPreviewInverse;
///
/// // Two decoupled first-order lags: delays (1, 1), no zeros.
/// let ss = MimoStateSpace::from_rows(
///     &[vec![0.5, 0.0], vec![0.0, 0.8]],
///     &[vec![1.0, 0.0], vec![0.0, 1.0]],
///     &[vec![1.0, 0.0], vec![0.0, 1.0]],
///     &[],
/// )?;
/// let plant = MimoPlant::discrete(ss, 0.01)?;
/// let mut inv = MimoPreviewInverse::new(&plant, 3)?;
/// for _ in 0..3 {
///     assert!(inv.push(&[1.0, 2.0])?.is_none()); // the buffer fills
/// }
/// let u0 = inv.push(&[1.0, 2.0])?.expect("u[0]");
/// // At rest: u = (1 - a) y, per output.
/// assert!((u0[0] - 0.5).abs() < 1e-12 && (u0[1] - 0.4).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct MimoPreviewInverse {
    preview: usize,
    m: usize,
    delays: Vec<usize>,
    /// `m` rows of `(N + 1) m` weights: row `a`, entry `i m + o` is `H_i[a, o]`.
    kernel: Vec<f64>,
    /// `L_s` row-major (`n_s x n_s`).
    ls: Vec<f64>,
    /// `F_s` row-major on the head `y[k..=k + r_max]` of the window (`n_s x (r_max + 1) m`,
    /// zero where `l > r_o`).
    fs: Vec<f64>,
    /// The head's length `(r_max + 1) m`.
    head: usize,
    /// `C_s` row-major (`m x n_s`).
    cs: Vec<f64>,
    /// `z_s` at rest at the outputs `y`: `rest_s y`, row-major (`n_s x m`).
    rest_s: Vec<f64>,
    /// `z_s[k]` of the next input due.
    zs: Vec<f64>,
    /// Scratch for the stable update.
    next: Vec<f64>,
    /// The last `N + 1` samples, stored twice (`2 (N + 1) m`) so the window is contiguous.
    buf: Vec<f64>,
    /// The input returned by the last [`push`](Self::push) (`m`).
    u: Vec<f64>,
    /// Samples pushed since the last reset.
    pushed: u64,
}

impl MimoPreviewInverse {
    /// The preview inverse of the discrete `plant` with `preview` samples of preview
    /// (`N >= max r_i`).
    ///
    /// # Errors
    /// [`PreviewError::ContinuousPlant`] for a continuous plant; [`PreviewError::TooShort`] for
    /// `preview < max r_i`; [`PreviewError::TooLong`] beyond [`MAX_PREVIEW`] (or a kernel of
    /// more than `MAX_PREVIEW` blocks' worth of entries); [`PreviewError::Plant`] for a
    /// transmission zero on (or within `1e-8` of) the unit circle or at `z = 1`.
    pub fn new(plant: &MimoPlant, preview: usize) -> Result<Self, PreviewError> {
        Self::with_hyperbolicity_tol(plant, preview, DiscreteOptions::default().hyperbolicity_tol)
    }

    /// [`new`](Self::new) with the distance from the unit circle within which a zero counts as
    /// on it (as [`PreviewInverse::with_hyperbolicity_tol`](super::PreviewInverse::with_hyperbolicity_tol)).
    ///
    /// # Errors
    /// As [`new`](Self::new), with this tolerance; [`PreviewError::Plant`] for an invalid one.
    pub fn with_hyperbolicity_tol(
        plant: &MimoPlant,
        preview: usize,
        hyperbolicity_tol: f64,
    ) -> Result<Self, PreviewError> {
        if plant.dt().is_none() {
            return Err(PreviewError::ContinuousPlant {
                states: plant.n(),
                outputs: plant.m(),
            });
        }
        DiscreteOptions {
            hyperbolicity_tol,
            ..DiscreteOptions::default()
        }
        .validate()?;
        let nf = plant.normal_form();
        let m = nf.m();
        let delays = nf.r.clone();
        let rmax = delays.iter().copied().max().unwrap_or(0);
        if preview < rmax {
            return Err(PreviewError::TooShort {
                preview,
                delay: rmax,
            });
        }
        // The kernel holds (N + 1) m^2 weights: bounded as a SISO kernel of MAX_PREVIEW.
        if preview > MAX_PREVIEW || (preview + 1).saturating_mul(m * m) > MAX_PREVIEW + 1 {
            return Err(PreviewError::TooLong {
                preview: preview as u64,
                max: ((MAX_PREVIEW + 1) / (m * m).max(1)).saturating_sub(1),
            });
        }
        let w = preview + 1;
        let width = w * m;
        let mut kernel = vec![0.0; m * width];
        // Feedthrough: u = u_xi xi + u_top y^(r), xi_o = (y_o[k], .., y_o[k + r_o - 1]).
        for a in 0..m {
            for (o, &ro) in delays.iter().enumerate() {
                for l in 0..ro {
                    kernel[a * width + l * m + o] += nf.u_xi[(a, nf.offsets[o] + l)];
                }
                kernel[a * width + ro * m + o] += nf.u_top[(a, o)];
            }
        }
        let mut out = Self {
            preview,
            m,
            delays,
            kernel,
            ls: Vec::new(),
            fs: Vec::new(),
            head: (rmax + 1) * m,
            cs: Vec::new(),
            rest_s: Vec::new(),
            zs: Vec::new(),
            next: Vec::new(),
            buf: vec![0.0; 2 * width],
            u: vec![0.0; m],
            pushed: 0,
        };
        let nw = nf.internal_dim();
        if nw == 0 {
            return Ok(out);
        }
        let split = Split::discrete(&nf.q, hyperbolicity_tol).map_err(LinearError::Split)?;
        let ns = split.n_stable;
        let nu = nw - ns;
        // F = T^{-1} [R | b] on the head (y[k], .., y[k + r_max]): column l m + o is the weight
        // of y_o[k + l] (R's column offsets[o] + l for l < r_o, b's column o for l = r_o).
        let head = (rmax + 1) * m;
        let mut rb = DMatrix::<f64>::zeros(nw, head);
        for (o, &ro) in out.delays.iter().enumerate() {
            for l in 0..ro {
                rb.set_column(l * m + o, &nf.r_xi.column(nf.offsets[o] + l));
            }
            rb.set_column(ro * m + o, &nf.b_top.column(o));
        }
        let f = &split.t_inv * rb;
        // u = .. + u_eta eta = .. + (u_eta T) z.
        let c = &nf.u_eta * &split.t;
        // z at rest at the outputs e_o, one column per output.
        let mut rest = DMatrix::<f64>::zeros(nw, m);
        for o in 0..m {
            let mut e = vec![0.0; m];
            e[o] = 1.0;
            let eq = nf.equilibrium(&e, true)?;
            rest.set_column(o, &(&split.t_inv * eq));
        }
        out.ls = row_major(&split.stable_block());
        out.fs = row_major(&f.rows(0, ns).into_owned());
        out.cs = row_major(&c.columns(0, ns).into_owned());
        out.rest_s = row_major(&rest.rows(0, ns).into_owned());
        out.zs = vec![0.0; ns];
        out.next = vec![0.0; ns];
        if nu > 0 {
            let lu = split.unstable_block();
            let lu_inv_t = lu
                .clone()
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: true })?
                .transpose();
            let tail_t = (lu - DMatrix::identity(nu, nu))
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: true })?
                .transpose();
            let fu = f.rows(ns, nu).into_owned();
            // P_j^T = L_u^{-T j} C_u^T (nu x m) for j = 0..=N, by repeated products.
            let mut p: Vec<DMatrix<f64>> = Vec::with_capacity(w);
            p.push(c.columns(ns, nu).transpose());
            for j in 1..w {
                let next = &lu_inv_t * &p[j - 1];
                p.push(next);
            }
            // H_i[:, o] -= sum_l P_{i-l+1} F_u[:, (l, o)] for i < N (j = i - l >= 0);
            // H_N[:, o] -= sum_l P_{N-l} (L_u - I)^{-1} F_u[:, (l, o)] (the held tail,
            // j >= N - l).
            let mut g = DVector::<f64>::zeros(m);
            for (o, &ro) in out.delays.iter().enumerate() {
                for l in 0..=ro {
                    let col = fu.column(l * m + o);
                    for i in l..preview {
                        p[i - l + 1].tr_mul_to(&col, &mut g);
                        for a in 0..m {
                            out.kernel[a * width + i * m + o] -= g[a];
                        }
                    }
                    let q = &tail_t * &p[preview - l];
                    q.tr_mul_to(&col, &mut g);
                    for a in 0..m {
                        out.kernel[a * width + preview * m + o] -= g[a];
                    }
                }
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

    /// The number of inputs and outputs `m`.
    pub fn m(&self) -> usize {
        self.m
    }

    /// The plant's delays `(r_1, .., r_m)`, one per output.
    pub fn delays(&self) -> &[usize] {
        &self.delays
    }

    /// The kernel: `m` rows of `(N + 1) m` weights on `(y[k], .., y[k + N])` (row `a`, entry
    /// `i m + o` is `H_i[a, o]`, the weight of `y_o[k + i]` in `u_a[k]`), row-major.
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

    /// Feed the next reference sample `y[k]` (`m` values, one per output); returns
    /// `u[k - N]` (`m` values, borrowed from the inverse until the next call) once `N + 1`
    /// samples are in (`None` while the buffer fills). Never allocates; a fixed cost per
    /// sample.
    ///
    /// # Errors
    /// [`PreviewError::SampleLength`] for a sample of other than `m` values;
    /// [`PreviewError::NonFiniteOutput`] naming the sample's index, the output and the value.
    /// Either way the state is unchanged: the stream goes on with the next good sample as
    /// `y[k]`.
    pub fn push(&mut self, y: &[f64]) -> Result<Option<&[f64]>, PreviewError> {
        let m = self.m;
        if y.len() != m {
            return Err(PreviewError::SampleLength {
                index: self.pushed,
                len: y.len(),
                expected: m,
            });
        }
        if let Some((output, &value)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PreviewError::NonFiniteOutput {
                index: self.pushed,
                output,
                value,
            });
        }
        let w = self.preview + 1;
        let width = w * m;
        if self.pushed == 0 {
            for (i, z) in self.zs.iter_mut().enumerate() {
                *z = dot(&self.rest_s[i * m..(i + 1) * m], y);
            }
        }
        let pos = (self.pushed % w as u64) as usize * m;
        self.buf[pos..pos + m].copy_from_slice(y);
        self.buf[pos + width..pos + width + m].copy_from_slice(y);
        self.pushed += 1;
        if self.pushed < w as u64 {
            return Ok(None);
        }
        // The window y[k..=k + N], k = pushed - w, starts at sample k mod w.
        let start = (self.pushed % w as u64) as usize * m;
        let window = &self.buf[start..start + width];
        let ns = self.zs.len();
        for (a, ua) in self.u.iter_mut().enumerate() {
            *ua = dot(&self.kernel[a * width..(a + 1) * width], window);
            if ns > 0 {
                *ua += dot(&self.cs[a * ns..(a + 1) * ns], &self.zs);
            }
        }
        if ns > 0 {
            let head_len = self.head;
            let head = &window[..head_len];
            for i in 0..ns {
                let row = &self.ls[i * ns..(i + 1) * ns];
                self.next[i] =
                    dot(row, &self.zs) + dot(&self.fs[i * head_len..(i + 1) * head_len], head);
            }
            std::mem::swap(&mut self.zs, &mut self.next);
        }
        Ok(Some(&self.u))
    }

    /// The inputs for a whole reference given row-major, `K x m` (sample `k`'s outputs at
    /// `y[k m..(k + 1) m]`), one input row per sample, also row-major `K x m`; the reference
    /// held at its first sample before and its last after (`N` more samples of it are pushed
    /// at the end). Resets before and after.
    ///
    /// # Errors
    /// [`PreviewError::RunLength`] when `y.len()` is not a multiple of `m`;
    /// [`PreviewError::NonFiniteOutput`] naming the first bad value.
    pub fn run(&mut self, y: &[f64]) -> Result<Vec<f64>, PreviewError> {
        let m = self.m;
        if y.len() % m != 0 {
            return Err(PreviewError::RunLength {
                len: y.len(),
                outputs: m,
            });
        }
        self.reset();
        let mut u = Vec::with_capacity(y.len());
        if y.is_empty() {
            return Ok(u);
        }
        let last = y.len() - m;
        let held = (0..self.preview).map(|_| &y[last..]);
        for sample in y.chunks_exact(m).chain(held) {
            match self.push(sample) {
                Ok(Some(uk)) => u.extend_from_slice(uk),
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

/// The entries of `m`, row by row.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}
