//! Property tests of the input paths: random mutations of the shipped configuration files never
//! panic (every outcome is a value or a typed error), and random rest-to-rest references on the
//! cart-pole either invert with a small replay error or fail with a typed error.

use std::panic::{catch_unwind, AssertUnwindSafe};

use proptest::prelude::*;
use stinv::inversion::{invert, InversionOptions, NoObserver};
use stinv::plants::CartPole;
use stinv::reference::RestToRest;
use stinv::scenario::{system_from_config, DiscreteScenario, Role};
use stinv::Config;

const EXAMPLES: &[&str] = &[
    include_str!("../../../../examples/cartpole.toml"),
    include_str!("../../../../examples/cartpole_samples.toml"),
    include_str!("../../../../examples/linear_tf.toml"),
    include_str!("../../../../examples/two_mass.toml"),
    include_str!("../../../../examples/discrete.toml"),
];

/// Replacement tokens a hostile user might type.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-1",
    "0.0",
    "\"x\"",
    "[]",
    "[[]]",
    "[1e308, 1e308]",
    "true",
    "[0, 0, 0, 0, 0, 0, 0, 0]",
    "{}",
    "-0.0",
    "1e6",
    "[nan]",
];

/// Everything a configuration can be asked for, short of long integrations: parse, build the
/// plants, the zero dynamics, and the discrete inverse (cheap).
fn exercise(text: &str) {
    let Ok(cfg) = Config::from_toml_str(text) else {
        return;
    };
    if let Ok(Some(sc)) = DiscreteScenario::from_config(&cfg) {
        let _ = sc.summary();
        let _ = sc.invert();
        return;
    }
    if let Ok(system) = system_from_config(&cfg, Role::Model) {
        let _ = system.zero_dynamics(0.0, 1e-8);
        if let Ok(traj) = cfg.trajectory() {
            let _ = system.window(&traj, &cfg.solver);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mutated_configs_never_panic(
        which in 0..EXAMPLES.len(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0..4usize, 0..TOKENS.len()), 1..4),
    ) {
        let mut text = EXAMPLES[which].to_string();
        for (at, op, tok) in edits {
            if text.is_empty() {
                break;
            }
            let mut i = at.index(text.len());
            while !text.is_char_boundary(i) {
                i -= 1;
            }
            match op {
                // Replace the number (or word) under the cursor by a token.
                0 => {
                    let start = text[..i].rfind(['=', '[', ',', '\n']).map_or(0, |p| p + 1);
                    let end = text[i..].find([',', ']', '\n']).map_or(text.len(), |p| i + p);
                    if start <= end {
                        text.replace_range(start..end, &format!(" {}", TOKENS[tok]));
                    }
                }
                // Delete a line.
                1 => {
                    let start = text[..i].rfind('\n').map_or(0, |p| p + 1);
                    let end = text[i..].find('\n').map_or(text.len(), |p| i + p + 1);
                    text.replace_range(start..end.min(text.len()), "");
                }
                // Duplicate a line.
                2 => {
                    let start = text[..i].rfind('\n').map_or(0, |p| p + 1);
                    let end = text[i..].find('\n').map_or(text.len(), |p| i + p);
                    let line = text[start..end].to_string();
                    text.insert_str(end, &format!("\n{line}"));
                }
                // Cut the file.
                _ => text.truncate(i),
            }
        }
        let outcome = catch_unwind(AssertUnwindSafe(|| exercise(&text)));
        prop_assert!(outcome.is_ok(), "panic on:\n{}", text);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random rest-to-rest moves of the cart: converged inverses replay well, the others are
    /// typed errors (never a panic, never a non-finite input).
    #[test]
    fn random_cart_moves_invert_or_fail_typed(
        height in prop_oneof![-2.0..-1e-3f64, 1e-3..2.0f64],
        duration in 0.4..3.0f64,
        smoothness in 3..6usize,
    ) {
        let plant = CartPole::default().plant().unwrap();
        let traj = RestToRest::new(1.0, 1.0 + duration, 0.0, height, smoothness).unwrap();
        let opts = InversionOptions::default();
        let result = catch_unwind(AssertUnwindSafe(|| invert(&plant, &traj, &opts, &mut NoObserver)));
        prop_assert!(result.is_ok(), "panic for height {height}, duration {duration}");
        if let Ok(Ok(inv)) = result {
            let replay = inv.replay_max_error.unwrap_or(0.0);
            prop_assert!(replay < 1e-7 * height.abs().max(1.0), "replay {replay:e}");
            let u = inv.u_max().unwrap();
            prop_assert!(u.is_finite());
        }
    }
}
