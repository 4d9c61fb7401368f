#!/usr/bin/env bash
# Run .ci/run the way CI does: on a fresh clone of the committed HEAD, in a sibling folder so
# that ../shared is beside it. Catches untracked files the tests need and missing install steps.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
dest="$(dirname "$repo")/ci-check"
rm -rf "$dest"
git clone -q "$repo" "$dest"
cd "$dest"
time CI=true bash .ci/run
