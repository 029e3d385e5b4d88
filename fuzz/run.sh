#!/bin/sh
# Runs a fuzz target for a while, from a corpus seeded with the scenes of scenes/.
#   fuzz/run.sh [TARGET] [SECONDS]      (default: scene_loader, 600)
# Needs cargo-fuzz (`cargo install cargo-fuzz`) and a nightly toolchain (`rustup toolchain
# install nightly`). Crashing inputs land in fuzz/artifacts/TARGET/; each one found is
# kept as a regression test in tests/fuzz_regressions.rs, its input in tests/fuzz/.
# The targets name every input fuzz.toml, in fuzz/: a seed that names an image file
# (scenes 1 and 2's probes/sky.hdr) is refused there for want of the file, so image
# decoding is not fuzzed from those seeds (tests/fuzz_regressions.rs renders them).
set -eu
cd "$(dirname "$0")"
target=${1:-scene_loader}
seconds=${2:-600}
corpus=corpus/$target
mkdir -p "$corpus"
cp ../scenes/*.toml ../tests/fuzz/*.toml "$corpus"/ 2>/dev/null || true
exec cargo +nightly fuzz run "$target" "$corpus" -- \
    -dict=scene.dict -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -max_len=8192 -print_final_stats=1
