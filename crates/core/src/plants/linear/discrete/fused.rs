//! The whole recursion in two passes for small sizes known at compile time: forward (the
//! forcings, the stable modes, the unstable forcings stored) and backward (the unstable modes
//! and the inputs). Same arithmetic as the general path's passes, in the same order per sample.

use super::recursion::{on_differences, Recursion};

impl Recursion<'_> {
    /// The fused kernel for the sizes `(d + 1, n_s, n_u)` it is compiled for, `None` otherwise.
    pub fn fused(&self) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let (ns, nu) = (self.z0_s.len(), self.z1_u.len());
        Some(match (self.d1, ns, nu) {
            (2, 1, 1) => self.fixed::<2, 1, 1>(),
            (2, 0, 1) => self.fixed::<2, 0, 1>(),
            (2, 1, 0) => self.fixed::<2, 1, 0>(),
            (3, 1, 1) => self.fixed::<3, 1, 1>(),
            (2, 2, 1) => self.fixed::<2, 2, 1>(),
            (2, 1, 2) => self.fixed::<2, 1, 2>(),
            (3, 0, 1) => self.fixed::<3, 0, 1>(),
            _ => return None,
        })
    }

    /// `(zs, zu, u)` on the computed range.
    #[allow(clippy::needless_range_loop)] // fixed-size index loops, unrolled
    fn fixed<const D1: usize, const NS: usize, const NU: usize>(
        &self,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let len = self.len;
        let y = self.y;
        let row = |i: usize| -> &[f64] { &self.f_rows[i * D1..(i + 1) * D1] };
        let mut zs = vec![0.0; len * NS];
        let mut zu = vec![0.0; len * NU];
        let mut u = vec![0.0; len];
        zs[..NS].copy_from_slice(self.z0_s);
        let mut cur = [0.0; NS];
        cur.copy_from_slice(self.z0_s);
        for j in 0..len - 1 {
            let w = &y[j..j + D1];
            let mut next = [0.0; NS];
            for i in 0..NS {
                let mut acc = on_differences(row(i), w);
                for l in 0..NS {
                    acc += self.ls[i * NS + l] * cur[l];
                }
                next[i] = acc;
            }
            zs[(j + 1) * NS..(j + 2) * NS].copy_from_slice(&next);
            cur = next;
            for i in 0..NU {
                zu[j * NU + i] = on_differences(row(NS + i), w);
            }
        }
        let c = self.coef;
        let input = |j: usize, zs_j: &[f64], zu_j: &[f64]| {
            let mut acc = on_differences(c.window, &y[j..j + D1]);
            for i in 0..NS {
                acc += c.ut_s[i] * zs_j[i];
            }
            for i in 0..NU {
                acc += c.ut_u[i] * zu_j[i];
            }
            acc
        };
        let mut curu = [0.0; NU];
        curu.copy_from_slice(self.z1_u);
        zu[(len - 1) * NU..].copy_from_slice(self.z1_u);
        u[len - 1] = input(len - 1, &zs[(len - 1) * NS..], &curu);
        for j in (0..len - 1).rev() {
            let mut diff = [0.0; NU];
            for i in 0..NU {
                diff[i] = curu[i] - zu[j * NU + i];
            }
            for i in 0..NU {
                let mut acc = 0.0;
                for l in 0..NU {
                    acc += self.lu_inv[i * NU + l] * diff[l];
                }
                curu[i] = acc;
            }
            zu[j * NU..(j + 1) * NU].copy_from_slice(&curu);
            u[j] = input(j, &zs[j * NS..(j + 1) * NS], &curu);
        }
        (zs, zu, u)
    }
}

#[cfg(test)]
mod tests {
    use crate::plants::linear::{poly, DiscreteOptions, DiscretePlant};
    use crate::reference::Trajectory;

    /// `prod (z - r)` for real roots.
    fn roots(r: &[f64]) -> Vec<f64> {
        r.iter().fold(vec![1.0], |p, &x| poly::mul(&p, &[1.0, -x]))
    }

    #[test]
    fn fused_and_general_paths_agree_on_every_fused_size() {
        // (d + 1, stable zeros, unstable zeros) of each fused size, and a plant that has it.
        let cases = [
            ((2, 1, 1), roots(&[0.5, 1.5]), roots(&[0.2, -0.3, 0.6])),
            ((2, 0, 1), roots(&[1.5]), roots(&[0.2, 0.6])),
            ((2, 1, 0), roots(&[0.5]), roots(&[0.2, 0.6])),
            ((3, 1, 1), roots(&[0.5, 1.5]), roots(&[0.2, -0.3, 0.6, 0.1])),
            (
                (2, 2, 1),
                roots(&[0.5, -0.4, 1.5]),
                roots(&[0.2, -0.3, 0.6, 0.1]),
            ),
            (
                (2, 1, 2),
                roots(&[0.5, 1.5, -2.0]),
                roots(&[0.2, -0.3, 0.6, 0.1]),
            ),
            ((3, 0, 1), roots(&[1.5]), roots(&[0.2, -0.3, 0.6])),
        ];
        let y = Trajectory::septic(0.0, 1.0, 0.2, 0.7).expect("valid");
        for ((d1, ns, nu), num, den) in cases {
            let plant = DiscretePlant::from_tf(&num, &den, 0.01).expect("valid plant");
            assert_eq!(plant.delay() + 1, d1);
            let opts = DiscreteOptions::default();
            let fused = plant.invert_with(&y, &opts, true).expect("inverse");
            let general = plant.invert_with(&y, &opts, false).expect("inverse");
            assert_eq!((fused.modes.ns, fused.z0.len() - fused.modes.ns), (ns, nu));
            let peak = general.u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(peak > 0.1, "{peak}");
            assert_eq!(fused.u.len(), general.u.len());
            for (a, b) in fused.u.iter().zip(&general.u) {
                assert!((a - b).abs() <= 1e-13 * peak, "{d1} {ns} {nu}: {a} vs {b}");
            }
            for (a, b) in fused.zu.iter().zip(&general.zu) {
                assert!((a - b).abs() <= 1e-13 * (1.0 + b.abs()), "{a} vs {b}");
            }
        }
    }
}
