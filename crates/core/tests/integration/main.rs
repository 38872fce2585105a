//! The core's integration tests, one module per file, in one test binary: one link of the
//! library instead of one per file (the release test build links each binary against the whole
//! crate with its debug lines). `preview_alloc.rs` stays a binary of its own: it installs a
//! counting global allocator, which would count the allocations of every test running beside it.
//!
//! `cargo test --release -p stinv --test integration receding::` runs one file's tests.

mod common;

mod cartpole_truth;
mod closed_loop;
mod discretize;
mod erased;
mod expression_truth;
mod integrate_dop853;
mod integrate_dopri5;
mod integrate_dynamic;
mod integrate_rodas;
mod inversion;
mod learn;
mod learn_trajectory;
mod linear_modal;
mod linear_modal60;
mod linear_truth;
mod mimo_closed_loop;
mod mimo_linear;
mod mimo_nonlinear;
mod model_dynamics;
mod model_zero_dynamics;
mod preview;
mod preview_continuous;
mod preview_mimo;
mod properties;
mod ptc;
mod receding;
mod spectral;
mod sweep;
mod sweep_discrete;
