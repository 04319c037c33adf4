#!/usr/bin/env bash
# Coverage-guided fuzzing of every parser: the libFuzzer targets in crates/*/fuzz/ (calibration formats, detector
# models, annotations and the whole evaluation, bags, ROS messages, images through the pixel limit), built on
# stable Rust without a sanitizer — the build `cargo fuzz build -s none` makes, without needing cargo-fuzz.
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]      (default: $SUNLIT_FUZZ_SECONDS or 60 s, all targets)
#   bash scripts/fuzz.sh 3600 bag_file                          a long campaign on one target
# Corpora live in target/fuzz-corpus/<crate>/<target>/ and grow from run to run (seeded from crates/*/fuzz/seeds
# and ../shared); a crash, a timeout or an out-of-memory stops that target, leaves its input under
# target/fuzz-artifacts/ and makes the script fail. Prints executions and coverage per target (also written to
# target/fuzz-report.txt).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
secs="${1:-${SUNLIT_FUZZ_SECONDS:-60}}"
shift || true
only=("$@")
shared="${SUNLIT_SHARED:-$root/../shared}/data"
host="$(rustc -vV | sed -n 's/^host: //p')"
export CARGO_TARGET_DIR="$root/target/fuzz"
# as cargo-fuzz with `-s none` (coverage counters, comparison tracing, stack depth, `cfg(fuzzing)`)
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares -Cllvm-args=-sanitizer-coverage-stack-depth \
-Cllvm-args=-simplifycfg-branch-fold-threshold=0 --cfg fuzzing -Cdebug-assertions"

# seeds from ../shared, per target (the committed ones in crates/*/fuzz/seeds/<target>/ come on top)
shared_seeds() {
  case "$1" in
    opencv_yaml) ls "$shared"/kinect2-calib/*/calib_*.yaml "$shared"/opencv-samples/*.yml ;;
    opencv_xml) ls "$shared"/opencv-samples/*.xml ;;
    iai_kinect2) ls "$shared"/kinect2-calib/*/calib_*.yaml ;;
    azure_kinect) ls "$shared"/azure-kinect/calibration.json ;;
    model_plain) ls "$shared"/hog-models/*.txt ;;
    image_decode) ls "$shared"/opencv-samples/left01.jpg "$shared"/inria-person/pos/crop001001a.png ;;
  esac 2>/dev/null || true
}

report="$root/target/fuzz-report.txt"
mkdir -p "$root/target"
printf '%-22s %-10s %10s %8s %8s %8s %s\n' target crate executions cov ft corpus result | tee "$report"
failed=0
for fuzz in crates/*/fuzz; do
  crate="$(basename "$(dirname "$fuzz")")"
  mapfile -t targets < <(sed -n '/^\[\[bin\]\]/,/^path/s/^name = "\(.*\)"/\1/p' "$fuzz/Cargo.toml")
  if [ "${#only[@]}" -gt 0 ]; then
    keep=()
    for t in "${targets[@]}"; do
      for o in "${only[@]}"; do [ "$t" = "$o" ] && keep+=("$t"); done
    done
    targets=("${keep[@]+"${keep[@]}"}")
  fi
  [ "${#targets[@]}" -gt 0 ] || continue
  cargo build --quiet --release --manifest-path "$fuzz/Cargo.toml" --target "$host" --bins \
    --config 'profile.release.debug="line-tables-only"'
  for t in "${targets[@]}"; do
    corpus="$root/target/fuzz-corpus/$crate/$t"
    seeds="$root/target/fuzz-seeds/$crate/$t"
    artifacts="$root/target/fuzz-artifacts/$crate/$t/"
    mkdir -p "$corpus" "$artifacts"
    rm -rf "$seeds" && mkdir -p "$seeds"
    [ -d "$fuzz/seeds/$t" ] && cp "$fuzz/seeds/$t"/* "$seeds"/
    # the eval targets start from the crate's sample annotation files
    [ "$crate" = sunlit-eval ] && cp "$fuzz/../tests/data"/* "$seeds"/
    while read -r f; do [ -n "$f" ] && cp "$f" "$seeds/$(basename "$(dirname "$f")")-$(basename "$f")"; done \
      < <(shared_seeds "$t")
    log="$root/target/fuzz-logs/$crate-$t.log"
    mkdir -p "$(dirname "$log")"
    result=ok
    "$CARGO_TARGET_DIR/$host/release/$t" "$corpus" "$seeds" -max_total_time="$secs" -print_final_stats=1 \
      -rss_limit_mb=2048 -timeout=10 -artifact_prefix="$artifacts" -close_fd_mask=1 > "$log" 2>&1 || {
      result="FAILED (log: ${log#"$root"/}, input under ${artifacts#"$root"/})"
      failed=1
    }
    execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)"
    last="$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)"
    cov="$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")"
    ft="$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")"
    corp="$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<< "$last")"
    printf '%-22s %-10s %10s %8s %8s %8s %s\n' "$t" "${crate#sunlit-}" "${execs:-?}" "${cov:-?}" "${ft:-?}" \
      "${corp:-?}" "$result" | tee -a "$report"
  done
done
exit "$failed"
