#!/usr/bin/env bash
# Screenshot a page (the replay from `yaks-rs render --html`, or an SVG) in headless Chromium,
# so a change to the page can be checked by eye. Not run by CI.
#
#   tools/screenshot-replay.sh REPLAY.html [OUT.png] [WIDTHxHEIGHT] [HASH]
#
# HASH is passed to the page as its #fragment: `step=120` shows step 120 (the default shows
# step 60, so the robot has moved and its rays show readings; `autoplay` plays it). Installs Debian's `chromium`
# package when it is missing (needs root and apt).
set -euo pipefail
page="${1:?usage: tools/screenshot-replay.sh REPLAY.html [OUT.png] [WIDTHxHEIGHT] [HASH]}"
out="${2:-${page%.*}.png}"
size="${3:-1400x1000}"
hash="${4:-step=60}"

browser="$(command -v chromium || command -v chromium-browser || true)"
if [ -z "$browser" ]; then
    echo "chromium not found: installing Debian's package" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    browser="$(command -v chromium)"
fi

abs="$(cd "$(dirname "$page")" && pwd)/$(basename "$page")"
case "$out" in /*) ;; *) out="$PWD/$out" ;; esac
profile="$(mktemp -d)"
trap 'rm -rf "$profile"' EXIT
"$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --hide-scrollbars --window-size="${size/x/,}" \
    --virtual-time-budget=2000 --screenshot="$out" "file://$abs#$hash" 2>/dev/null
echo "screenshot: $out"
