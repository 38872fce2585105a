//! The bounded solution of linear zero dynamics `eta' = Q eta + f(t)` by exponential
//! convolution, for any number of inputs and outputs.
//!
//! In the modal coordinates `z = T^{-1} eta` of the hyperbolic split of `Q`
//! ([`Split`](crate::linalg::Split)), `z_s' = L_s z_s + F_s(t)` (the stable zeros) and
//! `z_u' = L_u z_u + F_u(t)` (the unstable ones). The bounded solution is the causal
//! convolution of the forcing with `e^{L_s t}` and the anti-causal one with `e^{L_u t}`:
//! `z_s` runs forward from its rest value before the transition, `z_u` backward from its rest
//! value after it, each in its stable direction. Both are exponential integrators: the matrix
//! exponential of each step and 8-point Gauss-Legendre quadrature of the forcing (exact for
//! polynomial forcing of degree 15 times a smooth kernel to `(h |L|)^16 / 16!`, with the step
//! `h <= 1 / |lambda|max`), restarted at the reference's breakpoints; outside the transition
//! the forcing is constant and the solution is exact (rest value plus an exponential).
//! There is no iteration and no integrator tolerance.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim};

use super::LinearError;
use crate::linalg::split::Split;

/// Gauss-Legendre nodes on `[0, 1]` (8 points, exact for degree 15).
const NODES: [f64; 8] = [
    0.019_855_071_751_231_856,
    0.101_666_761_293_186_63,
    0.237_233_795_041_835_5,
    0.408_282_678_752_175_1,
    0.591_717_321_247_825,
    0.762_766_204_958_164_5,
    0.898_333_238_706_813_4,
    0.980_144_928_248_768_1,
];
/// Their weights (summing to 1).
const WEIGHTS: [f64; 8] = [
    0.050_614_268_145_188_13,
    0.111_190_517_226_687_24,
    0.156_853_322_938_943_64,
    0.181_341_891_689_180_98,
    0.181_341_891_689_180_98,
    0.156_853_322_938_943_64,
    0.111_190_517_226_687_24,
    0.050_614_268_145_188_13,
];

/// Gauss-Legendre nodes on `[0, 1]` (4 points, exact for degree 7), for steps short against
/// both the zeros and the transition (see [`Modal::rule`]).
const NODES4: [f64; 4] = [
    0.069_431_844_202_973_71,
    0.330_009_478_207_571_87,
    0.669_990_521_792_428_1,
    0.930_568_155_797_026_3,
];
/// Their weights.
const WEIGHTS4: [f64; 4] = [
    0.173_927_422_568_726_93,
    0.326_072_577_431_273_07,
    0.326_072_577_431_273_07,
    0.173_927_422_568_726_93,
];

/// The most quadrature steps over a transition (a zero far from the origin over a long
/// transition needs `|s| (t_f - t_0)` of them).
pub const MAX_STEPS: usize = 2_000_000;

/// Linear zero dynamics `eta' = Q eta + f(t)` in the modal coordinates of its hyperbolic split.
#[derive(Debug, Clone)]
pub(crate) struct Modal {
    /// `L_s`, `L_u`: the stable and unstable blocks.
    pub(crate) ls: DMatrix<f64>,
    pub(crate) lu: DMatrix<f64>,
    /// The rows of `T^{-1}` for each part (`z_s = T_s eta`).
    pub(crate) ts: DMatrix<f64>,
    pub(crate) tu: DMatrix<f64>,
    /// The columns of `T` for each part (`eta = C_s z_s + C_u z_u`).
    pub(crate) cols_s: DMatrix<f64>,
    pub(crate) cols_u: DMatrix<f64>,
    /// `L_s^{-1}`, `L_u^{-1}` (no zero at the origin: the split refuses it).
    ls_inv: DMatrix<f64>,
    lu_inv: DMatrix<f64>,
    /// The largest modulus of the zeros.
    radius: f64,
    /// The slowest decay rates `|Re lambda|` of the stable and the unstable zeros (the tails
    /// after and before a transition), `None` without such zeros.
    pub(crate) slowest: (Option<f64>, Option<f64>),
    /// The diagonal blocks (`1 x 1` per real zero, `2 x 2` per complex pair, one dense block for
    /// a clustered side: `Split::blocks`) of `L_s` and `L_u`: the steps propagate each block on
    /// its own slice.
    blocks: (Blocks, Blocks),
}

impl Modal {
    /// The split of `Q` with the relative hyperbolicity tolerance `tol`.
    ///
    /// # Errors
    /// [`LinearError::Split`] for a zero on (or near) the imaginary axis;
    /// [`LinearError::ZeroAtRest`] when a block cannot be inverted.
    pub(crate) fn new(q: &DMatrix<f64>, tol: f64) -> Result<Self, LinearError> {
        let m = q.nrows();
        if m == 0 {
            let empty = DMatrix::zeros(0, 0);
            return Ok(Self {
                ls: empty.clone(),
                lu: empty.clone(),
                ts: empty.clone(),
                tu: empty.clone(),
                cols_s: empty.clone(),
                cols_u: empty.clone(),
                ls_inv: empty.clone(),
                lu_inv: empty,
                radius: 0.0,
                slowest: (None, None),
                blocks: (Blocks(Vec::new()), Blocks(Vec::new())),
            });
        }
        let split = Split::new(q, tol).map_err(LinearError::Split)?;
        Self::from_split(&split)
    }

    /// The modal form of an existing split (its blocks, rows and columns as they are, so that
    /// the modal coordinates are the split's own).
    ///
    /// # Errors
    /// [`LinearError::ZeroAtRest`] when a block cannot be inverted.
    pub(crate) fn from_split<D: Dim>(split: &Split<D>) -> Result<Self, LinearError>
    where
        DefaultAllocator: Allocator<D, D>,
    {
        let inv = |l: &DMatrix<f64>| {
            if l.is_empty() {
                return Ok(l.clone());
            }
            l.clone()
                .try_inverse()
                .ok_or(LinearError::ZeroAtRest { discrete: false })
        };
        let (ls, lu) = (split.stable_block(), split.unstable_block());
        let blocks = (
            Blocks::of(split.stable_blocks()),
            Blocks::of(split.unstable_blocks()),
        );
        Ok(Self {
            blocks,
            ls_inv: inv(&ls)?,
            lu_inv: inv(&lu)?,
            ls,
            lu,
            ts: split.stable_rows(),
            tu: split.unstable_rows(),
            cols_s: split.stable_columns(),
            cols_u: split.unstable_columns(),
            radius: split
                .eigenvalues
                .iter()
                .map(|e| e.re.hypot(e.im))
                .fold(0.0, f64::max),
            slowest: (split.slowest_stable_rate(), split.slowest_unstable_rate()),
        })
    }

    /// The pieces of a dense output over `[ta, tb]` (sorted edges): the gaps between `ta`,
    /// `t0`, the `breaks` inside the window, `tf` and `tb` cut into equal pieces of at most
    /// half the quadrature step ([`Modal::step`] of `shortest`) inside the transition, so that
    /// on each piece `h |lambda|max <= 1/2` and the moving reference is resolved, and of at
    /// most `1 / (2 |lambda|max)` outside it (the solution there is a rest value plus
    /// exponentials, which the interpolant needs resolved alone).
    ///
    /// # Errors
    /// The number of pieces, when it exceeds `max` (a zero too fast for the window).
    pub(crate) fn dense_edges(
        &self,
        breaks: &[f64],
        [ta, tb]: [f64; 2],
        (t0, tf, shortest): (f64, f64, f64),
        max: usize,
    ) -> Result<Vec<f64>, u64> {
        let inside = 0.5 * self.step(shortest.max(0.0));
        let outside = if self.radius > 0.0 {
            0.5 / self.radius
        } else {
            f64::INFINITY
        };
        // The piece length of the gap [a, b].
        let length = |a: f64, b: f64| if a >= t0 && b <= tf { inside } else { outside };
        let mut cuts: Vec<f64> = [ta, t0, tf, tb]
            .into_iter()
            .chain(breaks.iter().copied())
            .filter(|t| *t >= ta && *t <= tb)
            .collect();
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let mut count = 0.0;
        for w in cuts.windows(2) {
            let h = length(w[0], w[1]);
            count += if h > 0.0 {
                ((w[1] - w[0]) / h).ceil().max(1.0)
            } else {
                1.0
            };
        }
        if count.is_nan() || count > max as f64 {
            return Err(if count.is_finite() {
                count as u64
            } else {
                u64::MAX
            });
        }
        let mut edges = Vec::with_capacity(count as usize + 1);
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            let h = length(a, b);
            let n = if h > 0.0 {
                ((b - a) / h).ceil().max(1.0) as usize
            } else {
                1
            };
            for k in 0..n {
                edges.push(a + (b - a) * k as f64 / n as f64);
            }
        }
        if let Some(last) = cuts.last() {
            edges.push(*last);
        }
        Ok(edges)
    }

    /// The quadrature step inside a transition whose shortest moving reference spans
    /// `shortest`: at most `1 / |s|max` and 1/64 of that span.
    pub(crate) fn step(&self, shortest: f64) -> f64 {
        let span = shortest;
        let h = span / 64.0;
        if self.radius > 0.0 {
            h.min(1.0 / self.radius)
        } else {
            h
        }
    }

    /// The number of quadrature steps a transition of length `span` needs, its shortest
    /// moving reference spanning `shortest`.
    ///
    /// # Errors
    /// The count, when it exceeds [`MAX_STEPS`] (a zero too fast for the transition).
    pub(crate) fn check_steps(&self, span: f64, shortest: f64) -> Result<(), u64> {
        let h = self.step(shortest);
        let steps = if span > 0.0 { (span / h).ceil() } else { 0.0 };
        if steps.is_nan() || steps > MAX_STEPS as f64 {
            return Err(if steps.is_finite() {
                steps as u64
            } else {
                u64::MAX
            });
        }
        Ok(())
    }

    /// The quadrature rule of a step `h` inside a transition whose shortest moving reference
    /// spans `shortest`: 4 points when `h |lambda|max <= 0.05` and `h <= shortest / 256` (the
    /// kernel's and a smooth reference's Taylor terms beyond degree 7 are then below
    /// `0.05^8 / 8! = 1e-15` of the step's integral, and a septic's forcing is of degree 7 at
    /// most), 8 points otherwise.
    fn rule(&self, h: f64, shortest: f64) -> (&'static [f64], &'static [f64]) {
        if h * self.radius <= 0.05 && h * 256.0 <= shortest {
            (&NODES4, &WEIGHTS4)
        } else {
            (&NODES, &WEIGHTS)
        }
    }

    /// `L_s^{-1}` and `L_u^{-1}`.
    pub(crate) fn inverses(&self) -> (&DMatrix<f64>, &DMatrix<f64>) {
        (&self.ls_inv, &self.lu_inv)
    }

    /// The diagonal blocks of `L_s`.
    pub(crate) fn stable_blocks(&self) -> &Blocks {
        &self.blocks.0
    }

    /// The diagonal blocks of `L_u`.
    pub(crate) fn unstable_blocks(&self) -> &Blocks {
        &self.blocks.1
    }

    /// `z_s*` at rest under the constant forcing `f`: `-L_s^{-1} F_s`.
    pub(crate) fn rest_s(&self, f: &DVector<f64>) -> DVector<f64> {
        -(&self.ls_inv * (&self.ts * f))
    }

    /// `z_u*` at rest under the constant forcing `f`: `-L_u^{-1} F_u`.
    pub(crate) fn rest_u(&self, f: &DVector<f64>) -> DVector<f64> {
        -(&self.lu_inv * (&self.tu * f))
    }

    /// `e^{-L_u T}`.
    pub(crate) fn decay(&self, preview: f64) -> DMatrix<f64> {
        expm(&self.lu, -preview)
    }

    /// `nodes` (sorted) with the gaps inside `[t0, tf]` split into quadrature steps
    /// ([`Modal::step`] of `shortest`).
    pub(crate) fn refine(&self, nodes: &[f64], t0: f64, tf: f64, shortest: f64) -> Vec<f64> {
        let h = self.step(shortest.max(0.0));
        let mut out = Vec::with_capacity(nodes.len() + ((tf - t0) / h).max(0.0) as usize + 2);
        for w in nodes.windows(2) {
            let (a, b) = (w[0], w[1]);
            out.push(a);
            if h > 0.0 && a >= t0 && b <= tf && b - a > h {
                let n = ((b - a) / h).ceil();
                for k in 1..n as usize {
                    out.push(a + (b - a) * k as f64 / n);
                }
            }
        }
        if let Some(last) = nodes.last() {
            out.push(*last);
        }
        out
    }

    /// `z_s` forward from rest before `t0` and `z_u` backward from rest after `tf`, at the
    /// nodes (sorted, `t0` and `tf` among them, refined by [`Modal::refine`]);
    /// `forcing(t, f)` writes `f(t)` into `f`, equal to `before` up to `t0` and to `after`
    /// from `tf` on. As [`Modal::sweeps_through`] with the identity as the input matrix.
    #[allow(clippy::type_complexity)]
    pub(crate) fn sweeps(
        &self,
        nodes: &[f64],
        forcing: &dyn Fn(f64, &mut DVector<f64>),
        before: &DVector<f64>,
        after: &DVector<f64>,
        times: (f64, f64, f64),
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
        let nw = self.ts.ncols();
        let identity = DMatrix::identity(nw, nw);
        self.sweeps_through(&identity, nodes, forcing, before, after, times)
    }

    /// The sweeps of [`Modal::sweeps`] for the forcing `f(t) = input p(t)`: `forcing(t, p)`
    /// writes `p(t)` (for a SISO linear plant the reference's jet `(y_d, .., y_d^(r))`, `input`
    /// then `[R | b]`), equal to `before` up to `t0` and to `after` from `tf` on. The modal
    /// coordinates of the input (`T_s input`, `T_u input`) are formed once, so that a node costs
    /// `O(n p)` rather than `O(n^2)`.
    ///
    /// One forward pass evaluates the forcing once per quadrature node (the Gauss-Legendre
    /// nodes are symmetric, so the backward sweep's mirrored nodes are the same) and keeps the
    /// unstable sweep's source term per step; the backward pass is then the blocks' products
    /// alone. Each step applies the exponential of each `1 x 1` or `2 x 2` block of the modal
    /// form (in closed form) to its slice: `O(n)` per product (a clustered side's dense block:
    /// its own exponential, `O(k^2)` per product). Nothing is allocated per step but the kept
    /// source.
    #[allow(clippy::type_complexity)]
    pub(crate) fn sweeps_through(
        &self,
        input: &DMatrix<f64>,
        nodes: &[f64],
        forcing: &dyn Fn(f64, &mut DVector<f64>),
        before: &DVector<f64>,
        after: &DVector<f64>,
        (t0, tf, shortest): (f64, f64, f64),
    ) -> (Vec<DVector<f64>>, Vec<DVector<f64>>) {
        let n = nodes.len();
        let (ns, nu, np) = (self.ls.nrows(), self.lu.nrows(), input.ncols());
        let (gs, gu) = (&self.ts * input, &self.tu * input);
        let mut zs = Vec::with_capacity(n);
        let (f0, f1) = (input * before, input * after);
        let (rest_s0, rest_s1) = (self.rest_s(&f0), self.rest_s(&f1));
        let (rest_u0, rest_u1) = (self.rest_u(&f0), self.rest_u(&f1));
        let mut stable = Stepper::new(&self.ls, &self.blocks.0, 1.0, self.slowest.0);
        let mut unstable = Stepper::new(&self.lu, &self.blocks.1, -1.0, self.slowest.1);
        // The unstable sweep's source per step inside the transition (None outside).
        let mut sources: Vec<Option<DVector<f64>>> = Vec::with_capacity(n);
        let mut f = DVector::zeros(np);
        let mut fs = DVector::zeros(ns);
        let mut fu = DVector::zeros(nu);
        let mut next = DVector::zeros(ns);
        let mut dz = DVector::zeros(ns);
        let mut z = rest_s0.clone();
        for (k, &b) in nodes.iter().enumerate() {
            if k > 0 {
                let a = nodes[k - 1];
                if b <= t0 || a >= tf {
                    let rest = if b <= t0 { &rest_s0 } else { &rest_s1 };
                    dz.copy_from(&z);
                    dz -= rest;
                    z.copy_from(rest);
                    let blocks = &self.blocks.0;
                    stable
                        .exp(b - a, a.abs().max(b.abs()))
                        .apply(blocks, &dz, &mut z, 1.0);
                    sources.push(None);
                } else {
                    let (h, scale) = (b - a, a.abs().max(b.abs()));
                    let rule = self.rule(h, shortest);
                    let (e, w) = stable.matrices(h, scale, rule);
                    e.apply(&self.blocks.0, &z, &mut next, 0.0);
                    let (_, wu) = unstable.matrices(h, scale, rule);
                    let mut source = DVector::zeros(nu);
                    let count = rule.0.len();
                    for i in 0..count {
                        forcing(a + rule.0[i] * h, &mut f);
                        fs.gemv(1.0, &gs, &f, 0.0);
                        w[i].apply(&self.blocks.0, &fs, &mut next, 1.0);
                        // The backward step's weight at node i is e^{-L_u (h - s)} at
                        // s = (1 - c_i) h: the unstable weights run mirrored.
                        fu.gemv(1.0, &gu, &f, 0.0);
                        wu[count - 1 - i].apply(&self.blocks.1, &fu, &mut source, 1.0);
                    }
                    std::mem::swap(&mut z, &mut next);
                    sources.push(Some(source));
                }
            } else {
                sources.push(None);
            }
            zs.push(z.clone());
        }
        let mut zu = vec![DVector::zeros(nu); n];
        let mut z = rest_u1.clone();
        let mut dz = DVector::zeros(nu);
        let mut next = DVector::zeros(nu);
        let blocks = &self.blocks.1;
        for k in (0..n).rev() {
            if k + 1 < n {
                let (a, b) = (nodes[k], nodes[k + 1]);
                match &sources[k + 1] {
                    None => {
                        let rest = if b <= t0 { &rest_u0 } else { &rest_u1 };
                        dz.copy_from(&z);
                        dz -= rest;
                        z.copy_from(rest);
                        unstable
                            .exp(b - a, a.abs().max(b.abs()))
                            .apply(blocks, &dz, &mut z, 1.0);
                    }
                    Some(source) => {
                        // z(a) = e^{-L h} z(b) - int_0^h e^{-L s} F(a + s) ds.
                        let rule = self.rule(b - a, shortest);
                        let (e, _) = unstable.matrices(b - a, a.abs().max(b.abs()), rule);
                        e.apply(blocks, &z, &mut next, 0.0);
                        next -= source;
                        std::mem::swap(&mut z, &mut next);
                    }
                }
            }
            zu[k].copy_from(&z);
        }
        (zs, zu)
    }
}

/// The diagonal blocks of the split's form ([`Split::blocks`]), `(first index, size)` with
/// size 1 (a real eigenvalue), 2 (a complex pair, `[[a, b], [-b, a]]`), or the dimension of a
/// side whose eigenvalues cluster (one dense block).
#[derive(Debug, Clone)]
pub(crate) struct Blocks(Vec<(usize, usize)>);

impl Blocks {
    /// `(first index, size)` of each block, in order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.0.iter().copied()
    }

    /// The blocks of the given sizes, in order.
    fn of(sizes: &[usize]) -> Self {
        let mut out = Vec::with_capacity(sizes.len());
        let mut i = 0;
        for &size in sizes {
            out.push((i, size));
            i += size;
        }
        Self(out)
    }
}

/// A block-diagonal matrix on [`Blocks`]: `size^2` entries (row major) per block.
#[derive(Debug, Clone)]
pub(crate) struct BlockMat(Vec<f64>);

impl BlockMat {
    /// `e^{sign L s}` of the block-diagonal part of `l`, block by block in closed form.
    pub(crate) fn exp(l: &DMatrix<f64>, blocks: &Blocks, sign: f64, s: f64) -> Self {
        let mut out = Vec::with_capacity(2 * l.nrows());
        let k = sign * s;
        for &(i, size) in &blocks.0 {
            if size == 1 {
                out.push((l[(i, i)] * k).exp());
            } else if size == 2 {
                out.extend_from_slice(&exp2([
                    l[(i, i)] * k,
                    l[(i, i + 1)] * k,
                    l[(i + 1, i)] * k,
                    l[(i + 1, i + 1)] * k,
                ]));
            } else {
                // A clustered side: the dense block's own exponential.
                let e = expm(&l.view((i, i), (size, size)).into_owned(), k);
                for r in 0..size {
                    out.extend((0..size).map(|c| e[(r, c)]));
                }
            }
        }
        Self(out)
    }

    /// The zero matrix.
    fn zeros(blocks: &Blocks) -> Self {
        let len = blocks.0.iter().map(|(_, s)| s * s).sum();
        Self(vec![0.0; len])
    }

    /// Times `c`.
    fn scaled(mut self, c: f64) -> Self {
        self.0.iter_mut().for_each(|v| *v *= c);
        self
    }

    /// `y = M x + beta y`.
    pub(crate) fn apply(&self, blocks: &Blocks, x: &DVector<f64>, y: &mut DVector<f64>, beta: f64) {
        let mut k = 0;
        for &(i, size) in &blocks.0 {
            if size == 1 {
                y[i] = beta * y[i] + self.0[k] * x[i];
                k += 1;
            } else if size == 2 {
                let m = &self.0[k..k + 4];
                let (x0, x1) = (x[i], x[i + 1]);
                y[i] = beta * y[i] + m[0] * x0 + m[1] * x1;
                y[i + 1] = beta * y[i + 1] + m[2] * x0 + m[3] * x1;
                k += 4;
            } else {
                let m = &self.0[k..k + size * size];
                for r in 0..size {
                    let mut v = beta * y[i + r];
                    for c in 0..size {
                        v += m[r * size + c] * x[i + c];
                    }
                    y[i + r] = v;
                }
                k += size * size;
            }
        }
    }
}

/// `y = e^{L s} x + beta y` for `L` block diagonal on `blocks`, block by block in closed form
/// (a dense block by its own exponential), without allocating for `1 x 1` and `2 x 2` blocks.
pub(crate) fn exp_apply(
    l: &DMatrix<f64>,
    blocks: &Blocks,
    s: f64,
    x: &[f64],
    y: &mut [f64],
    beta: f64,
) {
    for &(i, size) in &blocks.0 {
        if size == 1 {
            y[i] = beta * y[i] + (l[(i, i)] * s).exp() * x[i];
        } else if size == 2 {
            let m = exp2([
                l[(i, i)] * s,
                l[(i, i + 1)] * s,
                l[(i + 1, i)] * s,
                l[(i + 1, i + 1)] * s,
            ]);
            let (x0, x1) = (x[i], x[i + 1]);
            y[i] = beta * y[i] + m[0] * x0 + m[1] * x1;
            y[i + 1] = beta * y[i + 1] + m[2] * x0 + m[3] * x1;
        } else {
            let e = expm(&l.view((i, i), (size, size)).into_owned(), s);
            for r in 0..size {
                let v: f64 = (0..size).map(|c| e[(r, c)] * x[i + c]).sum();
                y[i + r] = beta * y[i + r] + v;
            }
        }
    }
}

/// `e^M` of a real `2 x 2` matrix `M = [[a, b], [c, d]]` (row major), in closed form: with
/// `mu = (a + d)/2` and `N = M - mu I`, `N^2 = q I` (`q = ((a - d)/2)^2 + b c`), so
/// `e^M = e^mu (cos w I + sin w / w N)` for `q = -w^2 < 0` (a complex pair) and
/// `e^mu (cosh w I + sinh w / w N)` for `q = w^2 >= 0`, the latter as the sum of the two
/// real exponentials `e^(mu +- w)` when `w` is large (no overflow of `cosh w` when
/// `mu + w <= 0`).
fn exp2([a, b, c, d]: [f64; 4]) -> [f64; 4] {
    let mu = 0.5 * (a + d);
    let alpha = 0.5 * (a - d);
    let q = alpha * alpha + b * c;
    let (ec, es) = if q < 0.0 {
        let w = (-q).sqrt();
        let e = mu.exp();
        (e * w.cos(), e * w.sin() / w)
    } else {
        let w = q.sqrt();
        if w < 20.0 {
            let e = mu.exp();
            let sinhc = if w > 0.0 { w.sinh() / w } else { 1.0 };
            (e * w.cosh(), e * sinhc)
        } else {
            let (p, m) = ((mu + w).exp(), (mu - w).exp());
            (0.5 * (p + m), 0.5 * (p - m) / w)
        }
    };
    [ec + es * alpha, es * b, es * c, ec - es * alpha]
}

/// The step lengths a [`Stepper`] keeps the matrices of: a uniform grid needs one, a dense
/// output's Chebyshev-Lobatto sub-steps (symmetric) half their number.
const CACHED_STEPS: usize = 24;

/// The matrices of one step length `h`: `e^{L h}` and the quadrature weights
/// `h w_i e^{L h (1 - c_i)}`, block by block.
struct StepMatrices {
    bits: u64,
    e: BlockMat,
    w: Vec<BlockMat>,
}

/// The matrices of the steps of `z' = sign L z + F` (`L` block diagonal on `blocks`), kept for
/// the last [`CACHED_STEPS`] step lengths (a uniform grid, or the repeating sub-steps of a
/// dense output, reuse them).
struct Stepper<'a> {
    l: &'a DMatrix<f64>,
    blocks: &'a Blocks,
    sign: f64,
    /// The slowest decay rate of `e^{sign L t}` (`min |Re lambda|`), 0 when unknown.
    rate: f64,
    /// Steps inside a transition (exponential and weights), oldest replaced first.
    full: Vec<StepMatrices>,
    next_full: usize,
    /// Steps outside a transition (the exponential alone).
    exps: Vec<(u64, BlockMat)>,
    next_exp: usize,
}

/// Put `item` into the ring `ring` (at most [`CACHED_STEPS`]) and return its index.
fn keep<T>(ring: &mut Vec<T>, next: &mut usize, item: T) -> usize {
    if ring.len() < CACHED_STEPS {
        ring.push(item);
        ring.len() - 1
    } else {
        let i = *next;
        ring[i] = item;
        *next = (i + 1) % CACHED_STEPS;
        i
    }
}

impl<'a> Stepper<'a> {
    fn new(l: &'a DMatrix<f64>, blocks: &'a Blocks, sign: f64, rate: Option<f64>) -> Self {
        Self {
            l,
            blocks,
            sign,
            rate: rate.unwrap_or(0.0),
            full: Vec::new(),
            next_full: 0,
            exps: Vec::new(),
            next_exp: 0,
        }
    }

    /// `e^{sign L h}`, kept for the last step lengths outside a transition (a uniform grid
    /// reuses it) and shared with [`Stepper::matrices`] for the same step.
    fn exp(&mut self, h: f64, scale: f64) -> &BlockMat {
        if let Some(i) = self.full.iter().position(|m| same_step(m.bits, h, scale)) {
            return &self.full[i].e;
        }
        let i = match self.exps.iter().position(|(b, _)| same_step(*b, h, scale)) {
            Some(i) => i,
            None => {
                // Beyond e^-745 every entry is below the smallest double: zero.
                let e = if h * self.rate > 745.0 {
                    BlockMat::zeros(self.blocks)
                } else {
                    BlockMat::exp(self.l, self.blocks, self.sign, h)
                };
                keep(&mut self.exps, &mut self.next_exp, (h.to_bits(), e))
            }
        };
        &self.exps[i].1
    }

    fn matrices(
        &mut self,
        h: f64,
        scale: f64,
        (nodes, weights): (&'static [f64], &'static [f64]),
    ) -> (&BlockMat, &[BlockMat]) {
        let found = self
            .full
            .iter()
            .position(|m| same_step(m.bits, h, scale) && m.w.len() == nodes.len());
        let i = match found {
            Some(i) => i,
            None => {
                let (l, blocks, sign) = (self.l, self.blocks, self.sign);
                let entry = StepMatrices {
                    bits: h.to_bits(),
                    e: BlockMat::exp(l, blocks, sign, h),
                    w: nodes
                        .iter()
                        .zip(weights)
                        .map(|(c, w)| BlockMat::exp(l, blocks, sign, h * (1.0 - c)).scaled(h * w))
                        .collect(),
                };
                keep(&mut self.full, &mut self.next_full, entry)
            }
        };
        (&self.full[i].e, &self.full[i].w)
    }
}

/// Whether `h` is the step whose bits are `bits`, to 8 ulps of the times `scale = max(|a|,
/// |b|)` it lies between: the gaps of a grid `t_k = k dt` differ in their last bits (the
/// times' own round-off), and taking the cached step moves a node by that round-off alone,
/// while computing the exponential again for each sample would cost `O(n^3)` per sample.
pub(crate) fn same_step(bits: u64, h: f64, scale: f64) -> bool {
    let cached = f64::from_bits(bits);
    let diff = (cached - h).abs();
    diff <= 8.0 * f64::EPSILON * scale && diff <= 1e-6 * h.abs()
}

/// `e^{L s}` (the empty matrix for an empty `L`).
pub(crate) fn expm(l: &DMatrix<f64>, s: f64) -> DMatrix<f64> {
    if l.is_empty() {
        l.clone()
    } else {
        (l * s).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form `2 x 2` exponential against the dense scaling and squaring of nalgebra
    /// (a different method): a complex pair, two real eigenvalues, a double one, and a fast
    /// decaying pair of real eigenvalues (`w` large, no overflow of `cosh w`).
    #[test]
    fn the_closed_form_2x2_exponential_matches_scaling_and_squaring() {
        for m in [
            [-0.3, 2.0, -1.5, -0.1],
            [0.5, 0.2, 0.1, 0.4],
            [-1.0, 1.0, 0.0, -1.0],
            [-30.0, 4.0, 9.0, -35.0],
        ] {
            let got = exp2(m);
            let want = DMatrix::from_row_slice(2, 2, &m).exp();
            for (k, g) in got.iter().enumerate() {
                let w = want[(k / 2, k % 2)];
                assert!(
                    (g - w).abs() <= 1e-13 * want.amax().max(1e-300),
                    "{m:?}: {got:?} vs {want}"
                );
            }
        }
        // e^{-800 t}-like blocks underflow to zero, not NaN.
        let tiny = exp2([-800.0, 10.0, -10.0, -800.0]);
        assert!(tiny.iter().all(|v| *v == 0.0), "{tiny:?}");
        let tiny = exp2([-800.0, 700.0, 700.0, -800.0]);
        assert!(
            tiny.iter().all(|v| v.is_finite() && v.abs() < 1e-40),
            "{tiny:?}"
        );
    }

    /// `eta' = q eta + f(t)` with one stable and one unstable zero, forced by a ramp: the bounded
    /// solution by hand. For `eta' = l eta + c t` on all of the line the bounded solution is
    /// `eta = -c t / l - c / l^2` for either sign of `l` (the polynomial particular solution);
    /// restricted to a ramp that starts at 0 and stops at 1 the exact solution is piecewise: it is
    /// checked here on `[0, 1]` through the exponentials of the two ends.
    #[test]
    fn a_ramp_through_a_saddle_has_its_bounded_solution_by_hand() {
        let (ls, lu) = (-2.0, 3.0);
        let q = DMatrix::from_row_slice(2, 2, &[ls, 0.0, 0.0, lu]);
        let modal = Modal::new(&q, 1e-8).unwrap();
        // f(t) = (t, t) clamped to [0, 1].
        let forcing = |t: f64, f: &mut DVector<f64>| f.fill(t.clamp(0.0, 1.0));
        let nodes = modal.refine(&[-1.0, 0.0, 0.25, 0.5, 1.0, 2.0], 0.0, 1.0, 1.0);
        let (zs, zu) = modal.sweeps(
            &nodes,
            &forcing,
            &DVector::zeros(2),
            &DVector::from_element(2, 1.0),
            (0.0, 1.0, 1.0),
        );
        // Stable: eta(0) = 0, eta' = ls eta + t  =>  eta = (e^{ls t} - 1)/ls^2 - t/ls.
        let stable = |t: f64| ((ls * t).exp() - 1.0) / (ls * ls) - t / ls;
        // Unstable: bounded after 1 means eta(1) = -1/lu (rest at f = 1); on [0, 1]
        // eta = p(t) + e^{lu (t - 1)} (eta(1) - p(1)), p(t) = -t/lu - 1/lu^2.
        let p = |t: f64| -t / lu - 1.0 / (lu * lu);
        let unstable = |t: f64| p(t) + (lu * (t - 1.0)).exp() * (-1.0 / lu - p(1.0));
        for (k, &t) in nodes.iter().enumerate() {
            let (s, u) = if t <= 0.0 {
                (0.0, unstable(0.0) * (lu * t).exp())
            } else if t >= 1.0 {
                (
                    -1.0 / ls + (stable(1.0) + 1.0 / ls) * (ls * (t - 1.0)).exp(),
                    -1.0 / lu,
                )
            } else {
                (stable(t), unstable(t))
            };
            let eta = &modal.cols_s * &zs[k] + &modal.cols_u * &zu[k];
            assert!((eta[0] - s).abs() < 1e-14, "t = {t}: {} vs {s}", eta[0]);
            assert!((eta[1] - u).abs() < 1e-14, "t = {t}: {} vs {u}", eta[1]);
        }
    }
}
