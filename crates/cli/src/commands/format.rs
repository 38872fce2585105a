//! Number formats shared by the tables of `eig` (continuous and discrete linear plants).

use stinv::linalg::split::Eigenvalue;

/// `v` with six decimals, or in exponent form when that would hide it (`|v| < 1e-3`).
pub fn fixed_or_exp(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.6e}")
    } else {
        format!("{v:.6}")
    }
}

/// An eigenvalue as `re` or `re+imj`, each part as [`fixed_or_exp`].
pub fn show(e: &Eigenvalue) -> String {
    if e.im == 0.0 {
        fixed_or_exp(e.re)
    } else {
        let im = fixed_or_exp(e.im.abs());
        format!(
            "{}{}{im}j",
            fixed_or_exp(e.re),
            if e.im < 0.0 { "-" } else { "+" }
        )
    }
}

/// The line that names the poles at rest (`s = 0`, or `z = 1` when `discrete`): the
/// integrators and rigid-body modes, whose static gain is infinite. `None` without such poles.
pub fn rest_poles_line(count: usize, discrete: bool) -> Option<String> {
    let at = if discrete { "z = 1" } else { "s = 0" };
    let gain = if discrete { "G(1)" } else { "G(0)" };
    match count {
        0 => None,
        1 => Some(format!(
            "one pole at {at} (an integrator): the static gain {gain} is infinite"
        )),
        2 => Some(format!(
            "two poles at {at} (a double integrator, a rigid body): the static gain {gain} is infinite"
        )),
        k => Some(format!("{k} poles at {at}: the static gain {gain} is infinite")),
    }
}

/// One line per (near) pole-zero cancellation of `eig`: the pair, their relative distance and
/// what to do about it.
/// `linear`: the plant is linear (the advice is a minimal realisation); otherwise the poles are
/// those of the linearisation at rest, where the mode is invisible or not driven.
pub fn cancellation_lines(
    list: &[stinv::zero_dynamics::Cancellation],
    linear: bool,
) -> Vec<String> {
    list.iter()
        .map(|c| {
            let what = if linear {
                "the model is (nearly) not minimal; the inverse is exact for it as given, but a minimal realisation (the common factor of num and den removed; python-control's minreal) is the better model"
            } else {
                "at rest the linearisation has a mode that the input does not move or the output does not see; the inverse is exact for the model as given"
            };
            format!(
                "pole-zero cancellation: zero {} and pole {} (relative distance {:.1e}): {what}",
                show(&c.zero),
                show(&c.pole),
                c.distance
            )
        })
        .collect()
}
