//! The notes of a result: what the caller should know about how it was obtained (a capped
//! window, sweeps on stiff zero dynamics, the solver `auto` fell back to).

use super::options::STIFF;

/// Append `text` to a result's note (`"; "` between notes).
pub(crate) fn add_note(note: &mut Option<String>, text: String) {
    match note {
        Some(n) => {
            n.push_str("; ");
            n.push_str(&text);
        }
        None => *note = Some(text),
    }
}

/// The note of sweeps on zero dynamics too stiff for them ([`STIFF`]): the fastest
/// eigenvalue's size `fastest` over a transition of `transition` s, with what to do: `hint`.
pub(crate) fn stiff_note(fastest: f64, transition: f64, hint: &str) -> String {
    format!(
        "the zero dynamics are stiff for explicit sweeps (max |lambda| = {fastest:.3e} over a {transition:.3e} s transition, stiffness {:.3e} > {STIFF}): their error estimate does not control u_d there, which may be off by percents; {hint}",
        fastest * transition
    )
}

/// [`stiff_note`]'s hint where the spectral method can be asked for.
pub(crate) const SPECTRAL_HINT: &str =
    "method = \"spectral\" (or \"auto\") solves it by collocation, which is not step-limited";
