#!/usr/bin/env bash
# The thesis's build experiment (SPEC.md §6, figure A) with today's compiler: re-runs the
# `per_sampler` and `unroll_vs_loop` benchmark groups under several builds, each into its
# own criterion baseline (named as below), then writes the report (reports/README.md and
# the charts), whose figure A puts the builds side by side.
#
#   o2           opt-level 2, baseline x86-64 (SSE2)
#   o3           opt-level 3, baseline x86-64
#   o3-nounroll  opt-level 3, baseline x86-64, LLVM's loop unrolling off
#   o3-native    opt-level 3, -C target-cpu=native
#   lto          opt-level 3, -C target-cpu=native, fat LTO, one codegen unit (the
#                bench profile's own settings)
#
# and the loops-versus-unrolling experiment over the whole tracer: the bench profile's
# build with another vector type as math::Vec3, measured in `unroll_vs_loop` only (its
# reference row; `cargo bench` itself measures the default, glam):
#
#   looped       feature vector-looped: every vector operation a loop over an array
#   unrolled     feature vector-unrolled: every vector operation written out by hand
#
# `vector` stands for these two.
#
# The first four build without LTO and with 16 codegen units. RUSTFLAGS overrides
# .cargo/config.toml, so each variant states its target CPU; each builds into its own
# target folder (target/variants/NAME) so that none rebuilds another's dependencies, and
# all write results to target/criterion. Criterion also writes every run to the `new`
# baseline, which the report takes as the default build: `lto` runs last because it is
# the bench profile's own build, so `new` ends as `cargo bench` would leave it; when a
# chosen list ends with another of the builds of figure A, the default build measures
# its groups again at the end, so that `new` never holds another build's results. On a
# 2-core machine each variant takes about 2 minutes to build and 3 to 4 to measure.
# Usage: reports/build-variants.sh [VARIANT...]
set -euo pipefail
cd "$(dirname "$0")/.."
all=(looped unrolled o2 o3 o3-nounroll o3-native lto)
chosen=()
for name in "${@:-${all[@]}}"; do
  if [[ $name == vector ]]; then chosen+=(looped unrolled); else chosen+=("$name"); fi
done
# Every name checked before anything runs: a run that stopped halfway would leave
# `new` holding another build's results.
for name in "${chosen[@]}"; do
  case $name in
    looped|unrolled|o2|o3|o3-nounroll|o3-native|lto) ;;
    *) echo "unknown variant '$name' (known: vector ${all[*]})" >&2; exit 1 ;;
  esac
done
export CRITERION_HOME="$PWD/target/criterion"
for name in "${chosen[@]}"; do
  case $name in
    looped|unrolled)
      echo "== $name: the bench profile with feature vector-$name" >&2
      CARGO_TARGET_DIR="target/variants/$name" \
        cargo bench --bench thesis --features "vector-$name" -- \
        --save-baseline "vector-$name" 'unroll_vs_loop/reference'
      continue ;;
    o2)          flags="-C target-cpu=x86-64"; opt=2; lto=false; cgu=16 ;;
    o3)          flags="-C target-cpu=x86-64"; opt=3; lto=false; cgu=16 ;;
    o3-nounroll) flags="-C target-cpu=x86-64 -C llvm-args=-unroll-threshold=0"; opt=3; lto=false; cgu=16 ;;
    o3-native)   flags="-C target-cpu=native"; opt=3; lto=false; cgu=16 ;;
    lto)         flags="-C target-cpu=native"; opt=3; lto=fat; cgu=1 ;;
    *) echo "unknown variant '$name' (known: vector ${all[*]})" >&2; exit 1 ;;
  esac
  echo "== $name: RUSTFLAGS='$flags', opt-level $opt, lto $lto, codegen-units $cgu" >&2
  RUSTFLAGS="$flags" \
    CARGO_PROFILE_BENCH_OPT_LEVEL=$opt CARGO_PROFILE_BENCH_LTO=$lto \
    CARGO_PROFILE_BENCH_CODEGEN_UNITS=$cgu CARGO_TARGET_DIR="target/variants/$name" \
    cargo bench --bench thesis -- --save-baseline "$name" 'per_sampler|unroll_vs_loop'
done
# The last of figure A's builds to run wrote `new`: unless it was `lto` (the default
# build), the default build writes it again.
last=""
for name in "${chosen[@]}"; do
  case $name in looped|unrolled) ;; *) last=$name ;; esac
done
if [[ -n $last && $last != lto ]]; then
  echo "== default build: per_sampler and unroll_vs_loop again, into \`new\` (after $last)" >&2
  cargo bench --bench thesis -- 'per_sampler|unroll_vs_loop'
fi
cargo run --release --quiet -- report
