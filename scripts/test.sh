#!/usr/bin/env bash
# Runs every test of coaxsim: the Rust unit, integration and doc tests, then the Python
# (pymavlink) tests against a real daemon. Creates .venv with pymavlink on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --all-targets
cargo test --doc

if [ -d tests/python ] && ls tests/python/test_*.py >/dev/null 2>&1; then
    if [ ! -x .venv/bin/python ]; then
        echo "test.sh: creating .venv for the Python tests (first run only, about a minute)"
        python3 -m venv .venv
        echo "test.sh: installing $(grep -v '^#' tests/python/requirements.txt | tr '\n' ' ')into .venv"
        .venv/bin/pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
    fi
    echo "test.sh: Python tests (pytest tests/python) against target/debug/coaxsim"
    # The binary `cargo test --all-targets` just built for the integration tests (dev profile,
    # optimised: see Cargo.toml). A separate `cargo build` would rebuild several crates, because
    # without the dev-dependencies their features unify differently.
    [ -x target/debug/coaxsim ] || cargo build --bin coaxsim
    COAXSIM_BIN="$PWD/target/debug/coaxsim" .venv/bin/python -m pytest -q tests/python
fi
