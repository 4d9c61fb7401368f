#!/bin/sh
# Wall time of a whole `yaks-rs evolve WORLD` run at the defaults (150 generations of 150,
# post-evaluation, the run folder written every generation), the release binary run RUNS
# times per world. With VS=path a second binary runs in turn with the first (A B A B ...),
# so both see the same drift of a shared machine's load; the script then prints the median
# of the per-pair ratios B/A and checks that each pair wrote the same best.net, last.net and
# checkpoint (a faster path must not change a run). The load average is printed before and
# after: quote the medians with it.
#
# With CALLGRIND=1 each binary runs once per world under callgrind instead, on one thread,
# and the script prints the whole run's instruction total (and B/A with VS): a figure that,
# unlike wall time, the machine's load does not move (needs valgrind; some 40 times slower).
#
# Usage: [RUNS=5] [THREADS=2] [BIN=path] [VS=path] [ARGS='--generations 40'] [CALLGRIND=1] tools/bench-evolve.sh [WORLD ...]
#   default worlds: worlds/avoid-walls.world worlds/maze.world. Without BIN it builds
#   `cargo build --release` and uses target/release/yaks-rs. ARGS are more `evolve` flags.
# Prints one line per run (wall, user, sys seconds) and a summary per world.
set -eu
cd "$(dirname "$0")/.."
if [ -z "${BIN:-}" ]; then
    cargo build --release --quiet
    BIN=target/release/yaks-rs
fi
RUNS=${RUNS:-5}
THREADS=${THREADS:-2}
ARGS=${ARGS:-}
if [ $# -eq 0 ]; then set -- worlds/avoid-walls.world worlds/maze.world; fi
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# One run of binary $1 on world $2 into $TMP/$3; appends "wall user sys" to $TMP/$3.times.
run() {
    rm -rf "$TMP/$3"
    # shellcheck disable=SC2086  # ARGS are words
    /usr/bin/time -f '%e %U %S' -a -o "$TMP/$3.times" "$1" -q evolve "$2" --threads "$THREADS" --out "$TMP/$3" $ARGS >/dev/null
}

median() { sort -n | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# The instruction total of one run of binary $1 on world $2 under callgrind, one thread.
instructions() {
    rm -rf "$TMP/$3"
    # shellcheck disable=SC2086  # ARGS are words
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$1" -q evolve "$2" --threads 1 --out "$TMP/$3" $ARGS \
        2>&1 >/dev/null | sed -n 's/.*Collected : //p'
}

if [ -n "${CALLGRIND:-}" ]; then
    for w in "$@"; do
        name=$(basename "$w" .world)
        a=$(instructions "$BIN" "$w" a)
        if [ -n "${VS:-}" ]; then
            b=$(instructions "$VS" "$w" b)
            echo "$name: instructions A $a, B $b, B/A $(echo "$a $b" | awk '{ printf "%.4f", $2 / $1 }')"
        else
            echo "$name: instructions $a (one run, one thread)"
        fi
    done
    exit 0
fi

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for w in "$@"; do
    name=$(basename "$w" .world)
    rm -f "$TMP/a.times" "$TMP/b.times"
    same=yes
    i=0
    while [ "$i" -lt "$RUNS" ]; do
        run "$BIN" "$w" a
        if [ -n "${VS:-}" ]; then
            run "$VS" "$w" b
            for f in best.net last.net checkpoint; do
                cmp -s "$TMP/a/$f" "$TMP/b/$f" || same=no
            done
        fi
        i=$((i + 1))
    done
    while read -r wall user sys; do echo "$name A: wall $wall s, user $user s, sys $sys s"; done <"$TMP/a.times"
    a=$(cut -d' ' -f1 "$TMP/a.times" | median)
    if [ -n "${VS:-}" ]; then
        while read -r wall user sys; do echo "$name B: wall $wall s, user $user s, sys $sys s"; done <"$TMP/b.times"
        b=$(cut -d' ' -f1 "$TMP/b.times" | median)
        ratio=$(paste -d' ' "$TMP/a.times" "$TMP/b.times" | awk '{ print $4 / $1 }' | median)
        echo "$name: median wall A $a s, B $b s, B/A $ratio (pair by pair), same bytes: $same"
    else
        echo "$name: median wall $a s over $RUNS runs, $THREADS threads"
    fi
done
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
