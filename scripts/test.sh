#!/usr/bin/env bash
# Runs every test of coaxsim: the Rust unit, integration and doc tests, then the Python
# package (built into .venv by maturin) with its tests, then the Python tests against a real
# daemon (pymavlink, MAVSDK, the browser). Creates .venv on first use.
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
    cat tests/python/requirements.txt python/tests/requirements.txt > .venv/.wanted.txt
    if ! cmp -s .venv/.wanted.txt .venv/.requirements.txt; then
        echo "test.sh: installing $(grep -hv '^#' tests/python/requirements.txt python/tests/requirements.txt | tr '\n' ' ')into .venv (a minute or two)"
        .venv/bin/pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt -r python/tests/requirements.txt
        cp .venv/.wanted.txt .venv/.requirements.txt
    fi
    # The Python package, as `pip install .` builds it (maturin is the PEP 517 backend), in the
    # dev profile so that it reuses the core crate compiled above (one target directory:
    # .cargo/config.toml).
    echo "test.sh: building the Python package into .venv (pip install .)"
    MATURIN_PEP517_ARGS="--profile dev" .venv/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps .
    # The binary `cargo test --all-targets` just built for the integration tests (dev profile,
    # optimised: see Cargo.toml). A separate `cargo build` would rebuild several crates, because
    # without the dev-dependencies their features unify differently.
    [ -x target/debug/coaxsim ] || cargo build --bin coaxsim
    export COAXSIM_BIN="$PWD/target/debug/coaxsim"
    echo "test.sh: the Python package's tests (pytest python/tests)"
    .venv/bin/python -m pytest -q python/tests
    echo "test.sh: Python tests (pytest tests/python) against target/debug/coaxsim"
    .venv/bin/python -m pytest -q -m "not radio" tests/python
    # Bad radios and the 3-minute soak wait on wall-clock time, not the CPU: side by side.
    echo "test.sh: radio links and the soak (pytest -m radio -n 6 tests/python)"
    .venv/bin/python -m pytest -q -m radio -n 6 tests/python
fi
