#!/usr/bin/env bash
# Runs the fuzz targets: fuzz/run.sh [SECONDS_EACH] [TARGET...]   (default 60 s, all targets)
# Seeds come from the shared data (seeds.py); corpora grow in fuzz/corpus/, crashes land in
# fuzz/artifacts/TARGET/ and make this script fail. Uses a nightly toolchain when rustup has
# one, else the stable one with RUSTC_BOOTSTRAP=1 (cargo fuzz passes -Z flags).
# Longer runs: fuzz/run.sh 1800 mp4   (or: cargo fuzz run mp4 fuzz/corpus/mp4 -- -jobs=2)
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(info_json parquet_episode mp4 mixture_toml urdf_mesh zip stats_file)

command -v cargo-fuzz >/dev/null || cargo install -q cargo-fuzz --version 0.13.2 --locked
if cargo +nightly --version >/dev/null 2>&1; then
  fuzz=(cargo +nightly fuzz)
else
  export RUSTC_BOOTSTRAP=1
  fuzz=(cargo fuzz)
fi
python3 seeds.py
# Coverage instrumentation on the release build users run (no debug assertions: rav1d's
# debug checks make one 640x480 frame take seconds, and what matters is what a user's
# binary does); no sanitizer: the code under test is Rust apart from openh264. The build
# lives outside the checkout so a fresh clone on the same machine reuses it.
opts=(-s none -O --target-dir "${ACEGO_FUZZ_TARGET_DIR:-$HOME/.cache/acego-view-fuzz-target}")
"${fuzz[@]}" build "${opts[@]}"
status=0
for t in "${targets[@]}"; do
  mkdir -p "artifacts/$t" "corpus/$t"
  log="$(mktemp)"
  # -timeout: one input running longer than 10 s is a hang; -rss_limit_mb: a runaway allocation.
  if "${fuzz[@]}" run "${opts[@]}" "$t" "corpus/$t" -- \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=1048576 \
      -artifact_prefix="artifacts/$t/" -print_final_stats=1 >"$log" 2>&1; then
    echo "fuzz $t: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') executions in ${seconds} s, no crash; corpus $(ls "corpus/$t" | wc -l) inputs"
  else
    status=1
    echo "fuzz $t: FAILED"
    grep -E 'panicked|ERROR|SUMMARY|Test unit written|timeout|out-of-memory' "$log" | head -20
  fi
  rm -f "$log"
done
exit $status
