#!/usr/bin/env bash
# Builds the browser build (release) and serves it on http://127.0.0.1:8080 with trunk,
# installing trunk and wasm-bindgen-cli first when they are missing (web/tools.sh).
#   web/serve.sh            then open http://127.0.0.1:8080 (add ?autotest=1 for the autotest)
set -euo pipefail
cd "$(dirname "$0")/.."
source web/tools.sh
cd web && exec trunk serve --release --offline "$@"
