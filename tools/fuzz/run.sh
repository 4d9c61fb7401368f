#!/usr/bin/env bash
# Fuzz every parser for SECONDS each (default 600), one target after another, with cargo-fuzz
# (libFuzzer, nightly). Not part of CI: a documented bench, see tools/fuzz/README.md.
#   tools/fuzz/run.sh [SECONDS] [TARGET...]     (FUZZ_MAX_LEN=BYTES: longest input, default 65536)
# Corpora grow in tools/fuzz/corpus/TARGET (git-ignored); crashes land in
# tools/fuzz/artifacts/TARGET. A summary line per target goes to stdout.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${1:-600}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(world ksim netfile csv checkpoint config protocol)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
rustup toolchain list | grep -q nightly || rustup toolchain install nightly --profile minimal

fuzz=tools/fuzz
seed() { # seed TARGET FILES...: start a target's corpus from real files (and its seeds/)
    local t="$1"; shift
    mkdir -p "$fuzz/corpus/$t"
    set -- "$@" "$fuzz/seeds/$t"/*
    for f in "$@"; do [ -f "$f" ] && cp -n "$f" "$fuzz/corpus/$t/" 2>/dev/null || true; done
}
ksim="${YAKS_KSIM_WORLDS:-../shared/worlds-upstream/ksim2/WORLD}"
seed world worlds/*.world "$ksim"/*
seed ksim "$ksim"/*
seed netfile tests/data/*.net
seed csv runs/*/log.csv
seed checkpoint runs/*/checkpoint
seed config runs/*/config
seed protocol protocol/sessions/*

for t in "${targets[@]}"; do
    mkdir -p "$fuzz/corpus/$t"
    log="$fuzz/artifacts/$t.log"
    mkdir -p "$fuzz/artifacts"
    # A run that finds a crash stops early and exits non-zero: report it and go on.
    if cargo +nightly fuzz run --fuzz-dir "$fuzz" "$t" "$fuzz/corpus/$t" -- \
        -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len="${FUZZ_MAX_LEN:-65536}" -print_final_stats=1 >"$log" 2>&1; then
        status=clean
    else
        status="FOUND (see $log and $fuzz/artifacts/$t/)"
    fi
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    echo "$t: ${seconds}s, ${runs} inputs, $(ls "$fuzz/corpus/$t" | wc -l) in corpus: $status"
done
