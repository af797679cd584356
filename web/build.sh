#!/usr/bin/env bash
# Build the static web bundle: index.html, acego_web.js, acego_web_bg.wasm in web/dist (or
# the folder given). Needs the wasm32 target, wasm-bindgen-cli 0.2.130 and, for the size
# pass, `npm ci` in web/ (binaryen's wasm-opt; Debian's breaks the module).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-web/dist}
profile=${ACEGO_WEB_PROFILE:-web}
cargo build -p acego-web --target wasm32-unknown-unknown --profile "$profile"
target_dir=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')
mkdir -p "$out"
wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section \
  --out-dir "$out" "$target_dir/wasm32-unknown-unknown/$profile/acego_web.wasm"
wasm=$out/acego_web_bg.wasm
before=$(stat -c %s "$wasm")
if [ "${WASM_OPT:-1}" != 0 ] && [ -x web/node_modules/.bin/wasm-opt ]; then
  # The features rustc's wasm32 target emits by default, plus SIMD (.cargo/config.toml).
  # -O1 over -Oz: 3.59 MB gzip against 3.81 (11.1 MB raw against 10.1) in 2 minutes, not 10.
  web/node_modules/.bin/wasm-opt ${WASM_OPT_FLAGS:--O1} --enable-bulk-memory --enable-nontrapping-float-to-int \
    --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue --enable-simd \
    -o "$wasm.opt" "$wasm"
  mv "$wasm.opt" "$wasm"
else
  echo "wasm-opt skipped (WASM_OPT=0, or not installed: npm ci in web/)" >&2
fi
cp web/index.html "$out/"
raw=$(stat -c %s "$wasm")
gz=$(gzip -9c "$wasm" | wc -c)
echo "web bundle in $out: acego_web_bg.wasm $raw bytes ($before before wasm-opt), $gz bytes gzip"
