#!/usr/bin/env bash
# Build the documentation site into target/docs/ (index.html at its root): the guide (docs/*.md),
# the Python API generated from stinv.__all__, the CLI reference from --help, the gallery (every
# examples/*.py runs here, and only here in the test command), and the rustdoc under
# target/docs/rust/. Warnings are errors; every local link of the result is checked.
#
# Run by scripts/test-all.sh after the wheel is installed; run alone it builds what is missing
# (the virtual environment, the wheel, the release binary, the rustdoc).
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV="${STINV_VENV:-.venv}"
START=$SECONDS

if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --upgrade pip
    "$VENV/bin/python" -m pip install --quiet "maturin>=1.9,<2" numpy scipy matplotlib "control>=0.10" sympy
fi
echo "== docs: Sphinx, MyST and numpydoc into $VENV"
"$VENV/bin/python" -m pip install --quiet -r docs/requirements.txt

if ! "$VENV/bin/python" -c "import stinv" 2> /dev/null; then
    echo "== docs: stinv is not installed in $VENV: building the wheel"
    "$VENV/bin/python" -m pip install --quiet "maturin>=1.9,<2" numpy scipy matplotlib "control>=0.10" sympy
    rm -rf target/wheels
    "$VENV/bin/maturin" build --release --quiet -o target/wheels
    "$VENV/bin/python" -m pip install --quiet --force-reinstall --no-deps target/wheels/stinv-*.whl
fi
if [ ! -x target/release/stinv ]; then
    echo "== docs: building the stinv binary"
    cargo build --release --quiet -p stinv-cli --bins
fi
if [ ! -f target/doc/stinv/index.html ]; then
    echo "== docs: cargo doc"
    RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --release --quiet
fi

echo "== docs: generated pages (API from stinv.__all__, CLI from --help, the gallery runs every example)"
"$VENV/bin/python" docs/generate.py --stinv target/release/stinv

echo "== docs: sphinx-build (warnings are errors)"
rm -rf target/docs
"$VENV/bin/python" -m sphinx -W --keep-going -q -b html docs target/docs

echo "== docs: the rustdoc into target/docs/rust/"
cp -r target/doc target/docs/rust
rm -f target/docs/rust/.lock
# cargo doc writes no page listing the crates (rustdoc's help and settings pages link one).
cat > target/docs/rust/index.html <<'HTML'
<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>stinv: Rust API</title></head>
<body><h1>stinv: Rust API</h1><ul>
<li><a href="stinv/index.html">stinv</a>: the library</li>
<li><a href="stinv_report/index.html">stinv_report</a>: tables, figures, the paper's reproduction</li>
<li><a href="_core/index.html">_core</a>: the Python extension module</li>
</ul><p><a href="../index.html">The guide</a></p></body></html>
HTML

"$VENV/bin/python" docs/check_links.py target/docs
echo "== docs: built target/docs/index.html in $((SECONDS - START)) s"
