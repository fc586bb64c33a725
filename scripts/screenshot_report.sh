#!/usr/bin/env bash
# Renders a report.html in headless Chromium (Debian's chromium): a PNG
# screenshot, and the page's own count of its images after load, so that a
# test or an example can check that it renders.
#   scripts/screenshot_report.sh REPORT.html SHOT.png [WIDTHxHEIGHT]
# Prints "images=N broken=B plots=P"; exits 1 when a picture is broken or the
# page did not report (the script in it did not run).
set -euo pipefail
html=$(realpath "$1")
shot=$(realpath -m "$2")
size=${3:-1400x3000}
chromium_bin=$(command -v chromium || command -v chromium-browser || true)
if [[ -z "$chromium_bin" ]]; then
  echo "screenshot_report: no chromium on PATH (Debian package chromium; scripts/setup.sh installs it)" >&2
  exit 2
fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
# The flags keep Chromium off the network (this machine has none) and out of
# the user's profile; --no-sandbox because CI runs as root.
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
  --disable-component-update --disable-sync --user-data-dir="$profile" --hide-scrollbars
  --virtual-time-budget=10000)
"$chromium_bin" "${flags[@]}" --window-size="${size/x/,}" --screenshot="$shot" "file://$html" > /dev/null 2>&1
dom=$("$chromium_bin" "${flags[@]}" --dump-dom "file://$html" 2> /dev/null | grep -o '<body[^>]*>' | head -1)
attr() { sed -n "s/.*data-$1=\"\([0-9]*\)\".*/\1/p" <<< "$dom"; }
images=$(attr images); broken=$(attr broken-images); plots=$(attr plots)
echo "images=${images:-?} broken=${broken:-?} plots=${plots:-?} screenshot=$shot"
[[ -s "$shot" && -n "$images" && "$broken" == 0 ]]
