#!/usr/bin/env bash
# The browser test: builds the release bundle with trunk, serves it on 127.0.0.1, loads it
# in Debian's headless Chromium with ?autotest=1 (the app presses a tendon key, clicks a
# stomach wall point, runs the policy to it and trains for 200 frames, then reports), checks
# every effect and the screenshots, then loads it over a throttled connection (the
# download's progress must show), with a recording in its URL (it must play it to the
# end) and with WebGL and WebGPU turned off (the page must say so). Prints the step rate, the frame rates and the bundle size, and
# the time of each phase.
#
#   web/test.sh [OUT_DIR]        (default: web/test-out)
#
# Installs what it needs when missing (web/tools.sh; as root on Debian): the wasm32
# target, trunk and wasm-bindgen-cli (outside the clone, so CI reuses them) and chromium.
set -euo pipefail
cd "$(dirname "$0")/.."
out="$(realpath -m "${1:-web/test-out}")"
mkdir -p "$out"

phase_start=$(date +%s)
phase() { # prints the time of the phase that just ended
    local now; now=$(date +%s)
    echo "-- phase '$1': $((now - phase_start)) s"
    phase_start=$now
}

echo "== web: tools"
source web/tools.sh chromium
echo "trunk $(trunk --version | cut -d' ' -f2), wasm-bindgen $bindgen, $(chromium --version 2>/dev/null)"
phase tools

echo "== web: trunk build --release"
(cd web && trunk build --release --offline)
phase build

echo "== web: bundle"
wasm=$(ls web/dist/*.wasm)
js=$(ls web/dist/endonav*.js)
size() { # raw and gzip -9 bytes of the files
    local raw gz
    raw=$(cat "$@" | wc -c)
    gz=$(cat "$@" | gzip -9 | wc -c)
    awk -v r="$raw" -v g="$gz" 'BEGIN { printf "%.2f MB raw, %.2f MB gzipped", r / 1e6, g / 1e6 }'
}
echo "bundle (wasm + js): $(size "$wasm" "$js")"
echo "  wasm $(size "$wasm"); js $(size "$js")"
shipped() { # the shipped files (src/rl/shipped.rs) under web/dist/assets
    size "${@/#/web/dist/assets/}"
}
echo "fetched before the page starts (π1 and the circle policy): $(shipped \
    policies/{pi1-free-cylinder,fig8-free-circle}/{policy.json,model.bpk})"
echo "fetched when the stomach scene opens (π3, the wall and its reachable set): $(shipped \
    policies/pi3-stomach-retrained/{policy.json,model.bpk} stomach/stomach.obj{,.reach.json})"

port=$((18000 + RANDOM % 1000))
python3 -m http.server "$port" --bind 127.0.0.1 --directory web/dist >/dev/null 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 50); do
    python3 -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:$port/')" 2>/dev/null && break
    sleep 0.2
done
phase bundle

# The page's timed steps (web/autotest.txt, part 2) are run again in the native app
# (release, headless) just before and just after the page, for the ratio: the host's speed
# drifts over a run, so the page is compared with both. A report, not a check: without a
# Vulkan or GL adapter (lavapipe) the headless app cannot start, and the page's own checks
# stand.
cargo build --release --quiet --bin endonav
native_bench() { # native_bench DIR: the native app's timed steps into DIR/autotest.json
    "${CARGO_TARGET_DIR:-target}/release/endonav" --autotest web/native-bench.txt \
        --out "$1" --headless >"$1.txt" 2>&1
}
echo "== web: the page's timed steps in the native app, before the page"
native_bench "$out/native-before" || echo "the native app did not run headless here ($out/native-before.txt)"
phase native-before

echo "== web: the autotest in headless Chromium"
python3 web/browser.py autotest "http://127.0.0.1:$port/index.html?autotest=1" "$out"
phase autotest

echo "== web: the page's timed steps in the native app, after the page"
if native_bench "$out/native" && [ -f "$out/native-before/autotest.json" ]; then
    python3 - "$out/autotest.json" "$out/native-before/autotest.json" "$out/native/autotest.json" <<'PY'
import json, sys
def rate(path):
    log = json.load(open(path))["log"]
    return next(e["bench_steps_per_s"] for e in log if e["instruction"].startswith("bench"))
page, before, after = (rate(p) for p in sys.argv[1:])
native = (before + after) / 2
print(f"control steps per second, 300 back to back: page {page:.1f}, native {before:.1f} "
      f"before and {after:.1f} after, page / native {page / native:.2f} "
      f"({page / before:.2f} to before, {page / after:.2f} to after)")
PY
else
    echo "the native app did not run headless here ($out/native.txt): no ratio"
fi
phase native

echo "== web: loading progress over a throttled connection"
python3 web/browser.py loading "http://127.0.0.1:$port/index.html" "$out"
phase loading

echo "== web: a recording given in the page's URL"
python3 web/browser.py recording "http://127.0.0.1:$port/index.html?recording=example-recording.json" "$out"
phase recording

echo "== web: the page without WebGL and WebGPU"
python3 web/browser.py nogl "http://127.0.0.1:$port/index.html" "$out"
phase no-webgl
echo "web test passed; report, console and screenshots in $out"
