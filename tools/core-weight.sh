#!/usr/bin/env bash
# The core's weight: the library without default features (ARCHITECTURE.md, "Crates and
# features") may pull in at most MAX crates and none of the heavy ones, and the Python wheel's
# build (the `python` feature alone, as pyproject.toml builds it) none of the CLI's or the
# live view's. Prints the counts; exits 1 if a limit is broken.
#   tools/core-weight.sh        (a few seconds: reads Cargo.lock, builds nothing)
set -euo pipefail
cd "$(dirname "$0")/.."

MAX=60
# Crates that only the features may bring: the live view's, PNG's, the CLI's, Python's.
CORE_FORBIDDEN="tokio axum hyper resvg tiny-skia clap indicatif pyo3"
# tiny-skia alone is the wheel's rasteriser (the feature `raster`), without resvg's SVG and fonts.
PYTHON_FORBIDDEN="tokio axum hyper resvg clap indicatif"

# The unique `name version` pairs of the normal (non-dev, non-build) dependency graph.
crates() {
    cargo tree --locked -e normal --prefix none --no-default-features "$@" |
        awk 'NF { print $1, $2 }' | sort -u
}

status=0
check() {
    local what="$1" forbidden="$2" max="$3"
    shift 3
    local list n
    list="$(crates "$@")"
    n="$(wc -l <<<"$list")"
    echo "$what: $n crates"
    if [ "$max" -gt 0 ] && [ "$n" -gt "$max" ]; then
        echo "error: $what has $n crates, more than $max: gate the new dependency behind a feature" >&2
        status=1
    fi
    for c in $forbidden; do
        if grep -q "^$c " <<<"$list"; then
            echo "error: $what depends on $c, which belongs behind a feature (see Cargo.toml)" >&2
            status=1
        fi
    done
}

check "core (--no-default-features)" "$CORE_FORBIDDEN" "$MAX"
check "python wheel (--no-default-features --features python)" "$PYTHON_FORBIDDEN" 0 --features python
exit "$status"
