#!/usr/bin/env bash
# The Python package (`crates/sunlit-py`): builds the `sunlit` wheel with maturin, installs it into .venv-peers
# (beside OpenCV, from scripts/setup-peers.sh) and runs its pytest suite, which also runs the `sunlit` command.
#   bash scripts/test-python.sh [--release] [pytest args]
# By default the `sunlit` binary is the test profile's (opt-level 2, already built by scripts/test.sh) and the wheel
# is built with `pytest`, the test profile's settings under a name `cargo rustc` does not turn into a test harness;
# --release builds the wheel users get (and the benchmark's).
set -euo pipefail
cd "$(dirname "$0")/.."
profile=test
wheel_profile=pytest
dir=debug
if [ "${1:-}" = "--release" ]; then
  profile=release
  wheel_profile=release
  dir=release
  shift
fi
py="$(bash scripts/setup-peers.sh | tail -n 1)"
"$py" -m pip install --quiet --disable-pip-version-check "maturin>=1.9.4,<2" "pytest>=7"
# the tests compare with `sunlit run`, `sunlit detect` and `sunlit eval`: the test profile's binary is the one
# `cargo test --workspace --all-targets` (scripts/test.sh) builds, so after it this is a no-op (`cargo build -p
# sunlit` would unify other features and build the workspace again)
if [ "$profile" = test ]; then
  cargo test --workspace --all-targets --no-run
else
  cargo build --profile "$profile" -p sunlit
fi
rm -f target/wheels/sunlit-*.whl
"$py" -m maturin build --profile "$wheel_profile" -m crates/sunlit-py/Cargo.toml --out target/wheels
"$py" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps target/wheels/sunlit-*.whl
SUNLIT_BIN="$PWD/target/$dir/sunlit" PYTHONDONTWRITEBYTECODE=1 \
  "$py" -m pytest -p no:cacheprovider crates/sunlit-py/tests "$@"
