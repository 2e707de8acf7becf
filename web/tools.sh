#!/usr/bin/env bash
# Installs what the browser build needs when it is missing, for web/serve.sh and
# web/test.sh (sourced by both): the wasm32 target (rustup), trunk and the
# wasm-bindgen-cli that matches Cargo.lock into $ENDONAV_TOOLS (default
# /var/cache/endonav-tools, or ~/.cache/endonav-tools when that is not writable), outside
# the clone so CI keeps them between runs, with wasm-opt (binaryen from npm). With
# `chromium` as argument it also installs Debian's chromium (as root) for the browser test.
tools="${ENDONAV_TOOLS:-/var/cache/endonav-tools}"
if ! mkdir -p "$tools" 2>/dev/null || [ ! -w "$tools" ]; then
    tools="$HOME/.cache/endonav-tools"
    mkdir -p "$tools"
fi
export PATH="$tools/bin:$HOME/.cargo/bin:$PATH"
rustup target list --installed | grep -q wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
if ! trunk --version 2>/dev/null | grep -q "0.21.14"; then
    # trunk 0.22 needs a newer rustc than the one this project pins.
    cargo install trunk --version 0.21.14 --locked --root "$tools"
fi
# wasm-bindgen-cli must match the wasm-bindgen crate in Cargo.lock exactly.
bindgen=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"/\1/p')
if ! wasm-bindgen --version 2>/dev/null | grep -q "$bindgen"; then
    cargo install wasm-bindgen-cli --version "$bindgen" --root "$tools"
fi
# wasm-opt at the version web/Trunk.toml names, from the npm registry (binaryen.js, run by
# the machine's Node.js; Debian's binaryen 108 breaks wasm-bindgen's externref table).
export PATH="$tools/binaryen/node_modules/.bin:$PATH"
if ! wasm-opt --version 2>/dev/null | grep -q "version_123"; then
    npm install --silent --no-audit --no-fund --prefix "$tools/binaryen" binaryen@123.0.0
fi
if [ "${1:-}" = chromium ] && ! command -v chromium >/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
# The crates of every target (trunk then builds offline, and so never downloads a tool).
cargo fetch --quiet
