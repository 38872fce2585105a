#!/usr/bin/env bash
# Run every test of stinv: the Rust workspace (unit, integration and doc tests), the Python
# package (built into its own virtual environment with maturin, tested with pytest, doctests
# included) and the documentation site (scripts/docs.sh). Needs only Rust and Python >= 3.10;
# everything else is installed into .venv.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV="${STINV_VENV:-.venv}"
START=$SECONDS
# Each stage's banner carries the seconds since the start, so a CI log shows where the time goes.
stage() { echo "== [$((SECONDS - START)) s] $*"; }

stage "cargo fmt --check"
cargo fmt --all -- --check

stage "cargo test (release: the numerical tests integrate stiff-ish systems)"
cargo test --workspace --release

stage "the CLI binary (the Python tests compare with it)"
cargo build --workspace --release --bins

stage "examples: the Rust examples and every configuration file in examples/ run"
cargo run --release --quiet -p stinv --example cartpole > /dev/null
cargo run --release --quiet -p stinv --example time_invert -- exact auto 2 > /dev/null
cargo run --release --quiet -p stinv --example time_invert -- exact auto 2 2 - cart-pole > /dev/null
for config in examples/*.toml; do
    target/release/stinv eig --config "$config" > /dev/null
    target/release/stinv invert --config "$config" --quiet > /dev/null
    # Plants with several inputs (one [[trajectory]] per output) run in closed loop too
    # (u = u_d + K (x_d - x)); the commands that take single-input plants only must refuse
    # them cleanly (exit 2, no panic).
    target/release/stinv simulate --config "$config" > /dev/null
    if grep -q '^\[\[trajectory\]\]' "$config"; then
        status=0
        target/release/stinv learn --config "$config" > /dev/null 2>&1 || status=$?
        [ "$status" -eq 2 ] || { echo "learn on $config: exit $status, not 2" >&2; exit 1; }
    fi
done

stage "cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --release

stage "cargo clippy"
cargo clippy --workspace --all-targets --release -- -D warnings

stage "the solver alone: stinv without its front-end feature compiles neither TOML, JSON nor rayon"
# `cargo check`: whether it compiles is the question, no code needs generating.
cargo check --release --quiet -p stinv --no-default-features --lib
if cargo tree -p stinv --no-default-features -e normal --prefix none | grep -E "^(toml|serde_json|rayon) "; then
    echo "stinv --no-default-features still depends on the crates above" >&2
    exit 1
fi

stage "Python: virtual environment $VENV"
if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet "maturin>=1.9,<2" numpy scipy pytest pytest-timeout matplotlib "control>=0.10" hypothesis sympy mpmath dask distributed pandas

stage "Python: build and install the wheel"
rm -rf target/wheels
"$VENV/bin/maturin" build --release --quiet -o target/wheels
"$VENV/bin/python" -m pip install --quiet --force-reinstall --no-deps target/wheels/stinv-*.whl

stage "benchmark script smoke test (no timing asserted)"
"$VENV/bin/python" benches/compare_scipy.py --quick > /dev/null
"$VENV/bin/python" benches/linear_fft.py --quick > /dev/null
"$VENV/bin/python" benches/mechanical.py --quick > /dev/null
"$VENV/bin/python" benches/sweep_scaling.py --quick > /dev/null

stage "documentation site into target/docs (runs every examples/*.py for the gallery)"
bash scripts/docs.sh

stage "pytest"
# --timeout-method thread: a test stuck inside a Rust call (which no signal interrupts) ends the
# run with its stack dumped instead of hanging CI.
"$VENV/bin/python" -m pytest -q --durations=15 --timeout 600 --timeout-method thread python/tests --doctest-modules "$("$VENV/bin/python" -c 'import stinv, os; print(os.path.dirname(stinv.__file__))')"

stage "all tests passed"
