#!/usr/bin/env bash
# Runs every test of coaxsim: the Rust unit, integration and doc tests, then the Python
# (pymavlink) tests against a real daemon. Creates .venv with pymavlink on first use.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --all-targets
cargo test --doc

if [ -d tests/python ] && ls tests/python/test_*.py >/dev/null 2>&1; then
    if [ ! -x .venv/bin/python ]; then
        echo "test.sh: creating .venv for the Python tests (first run only)"
        python3 -m venv .venv
    fi
    # (Re)install when the requirements changed since the last install.
    if ! cmp -s tests/python/requirements.txt .venv/.requirements.txt; then
        echo "test.sh: installing $(grep -v '^#' tests/python/requirements.txt | tr '\n' ' ')into .venv (about a minute)"
        .venv/bin/pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
        cp tests/python/requirements.txt .venv/.requirements.txt
    fi
    echo "test.sh: Python tests (pytest tests/python) against target/debug/coaxsim"
    # The binary `cargo test --all-targets` just built for the integration tests (dev profile,
    # optimised: see Cargo.toml). A separate `cargo build` would rebuild several crates, because
    # without the dev-dependencies their features unify differently.
    [ -x target/debug/coaxsim ] || cargo build --bin coaxsim
    COAXSIM_BIN="$PWD/target/debug/coaxsim" .venv/bin/python -m pytest -q tests/python
fi
