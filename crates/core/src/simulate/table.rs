//! A feedforward tabulated at fixed times, shared read-only by many closed loops.
//!
//! A closed loop evaluates its feedforward `(x_d, u_d)` at the integrator's stages (which
//! depend on the plant) and at every time of the output grid (which does not: it is
//! `t_start, t_start + dt, ..` of the run's options). A sweep runs many plants on the same
//! grid with the same nominal inverse, so it evaluates that inverse at the grid once
//! ([`FeedforwardTable::sample`]) and every variant reads the table there ([`Tabulated`]);
//! at any other time the inverse itself is evaluated. The table holds the inverse's own values
//! at exactly those times, so a run reads the same numbers either way.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OVector, U1};

use super::Feedforward;
use crate::inversion::InversionError;
use crate::system::DynInverse;

/// `(x_d(t), u_d(t))` of an inverse at a sorted list of times.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedforwardTable {
    t: Vec<f64>,
    /// The states, `n` per time, one after the other.
    x: Vec<f64>,
    u: Vec<f64>,
    n: usize,
}

impl FeedforwardTable {
    /// The values of `inverse` at `times` (sorted increasing: the output grid of a run).
    ///
    /// # Errors
    /// [`InversionError::InvalidTime`] for a NaN time or times not increasing; an evaluation
    /// error of the inverse.
    pub fn sample(inverse: &dyn DynInverse, times: &[f64]) -> Result<Self, InversionError> {
        let increasing = |w: &&[f64]| w[0].partial_cmp(&w[1]) == Some(std::cmp::Ordering::Less);
        if let Some(w) = times.windows(2).find(|w| !increasing(w)) {
            return Err(InversionError::InvalidTime { t: w[1] });
        }
        let mut table = Self {
            t: Vec::with_capacity(times.len()),
            x: Vec::new(),
            u: Vec::with_capacity(times.len()),
            n: 0,
        };
        inverse.visit_rows(&mut times.iter().copied(), &mut |row| {
            table.n = row.x.len();
            table.t.push(row.t);
            table.x.extend_from_slice(&row.x);
            table.u.push(row.u);
            std::ops::ControlFlow::Continue(())
        })?;
        Ok(table)
    }

    /// The times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The number of states per time.
    pub fn states(&self) -> usize {
        self.n
    }

    /// `(x_d, u_d)` at `t` if `t` is one of the table's times (exactly), else `None`.
    #[inline]
    pub fn lookup(&self, t: f64) -> Option<(&[f64], f64)> {
        let k = self.t.binary_search_by(|p| p.total_cmp(&t)).ok()?;
        Some((&self.x[k * self.n..(k + 1) * self.n], self.u[k]))
    }
}

/// A feedforward read from a [`FeedforwardTable`] at the table's times and evaluated by
/// `inner` at any other time (see the module).
#[derive(Debug, Clone, Copy)]
pub struct Tabulated<'a, F> {
    /// The feedforward the table was sampled from.
    pub inner: F,
    /// Its values at the table's times.
    pub table: &'a FeedforwardTable,
}

impl<X: Dim, F: Feedforward<X>> Feedforward<X> for Tabulated<'_, F>
where
    DefaultAllocator: Allocator<X>,
{
    type Hint = F::Hint;

    #[inline]
    fn desired(&self, t: f64, hint: &mut Self::Hint) -> Option<(OVector<f64, X>, f64)> {
        match self.table.lookup(t) {
            Some((x, u)) => {
                let dim = X::from_usize(x.len());
                Some((OVector::<f64, X>::from_fn_generic(dim, U1, |i, _| x[i]), u))
            }
            None => self.inner.desired(t, hint),
        }
    }

    fn output(&self, t: f64) -> f64 {
        self.inner.output(t)
    }

    fn breakpoints(&self) -> Vec<f64> {
        self.inner.breakpoints()
    }
}
