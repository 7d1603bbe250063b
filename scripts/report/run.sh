#!/usr/bin/env bash
# The HTML report of every shipped example, checked in headless Chromium (issue 16, item 1).
#
#   bash scripts/report/run.sh [--mountopt BIN] [--keep DIR]
#
# For each problems/*.toml: `analyze --out D --report`, and, where the file has the
# section, `optimize` ([optimize], budget 2000), `robust` ([tolerance], 2000 samples) and
# `vehicle --stages` ([vehicle]), each with --report; then `mountopt report` of several
# directories into one page with --pdf. Each page goes through
# scripts/report/check_page.py (no console message, no network request, every plot an
# <svg> with its <title>, a non-blank screenshot, the PDF's page count), after the
# checker's own self-test (pages made to fail must fail). Needs chromium and python3-pil
# (installed here when missing, as root on Debian). --keep DIR keeps the screenshots.
# Exit 1 on any failure; prints "N passed, 0 failed" at the end.
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=target/release/mountopt
KEEP=""
while [ $# -gt 0 ]; do
    case "$1" in
        --mountopt) BIN="$2"; shift 2 ;;
        --keep) KEEP="$2"; shift 2 ;;
        *) echo "usage: $0 [--mountopt BIN] [--keep DIR]" >&2; exit 2 ;;
    esac
done
[ -x "$BIN" ] || { echo "report: $BIN not found (cargo build --release first)" >&2; exit 2; }
command -v chromium >/dev/null || { apt-get update && apt-get install -y chromium; }
python3 -c "import PIL" 2>/dev/null || { apt-get update && apt-get install -y python3-pil; }
CHECK="python3 scripts/report/check_page.py"
KEEPARG=()
[ -n "$KEEP" ] && KEEPARG=(--keep "$KEEP")
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
PASSED=0
FAILED=0

$CHECK --self-test || { echo "report: the checker's self-test failed" >&2; exit 1; }

run() { # name, kind, then the command's arguments
    local name="$1" kind="$2"; shift 2
    local out="$WORK/$name"
    if ! "$BIN" "$@" --out "$out" --report > "$WORK/$name.log" 2>&1; then
        echo "report: '$BIN $* --out $out --report' failed:" >&2; cat "$WORK/$name.log" >&2
        FAILED=$((FAILED + 1)); return
    fi
    if $CHECK "$out/report.html" "$kind" "${KEEPARG[@]}"; then
        PASSED=$((PASSED + 1))
    else
        FAILED=$((FAILED + 1))
    fi
}

for p in problems/*.toml; do
    n=$(basename "$p" .toml)
    run "analyze-$n" analyze analyze "$p"
    grep -q '^\[optimize' "$p" && run "optimize-$n" optimize optimize "$p" --budget 2000 --quiet
    grep -q '^\[tolerance' "$p" && run "robust-$n" robust robust "$p" --samples 2000 --quiet
    grep -q '^\[vehicle' "$p" && run "vehicle-$n" vehicle vehicle "$p" --stages
done

# One page of several directories, through `mountopt report --pdf`.
"$BIN" report "$WORK/analyze-thesis" "$WORK/optimize-thesis-stiffness" "$WORK/robust-thesis-robust" \
    "$WORK/vehicle-vehicle" --out "$WORK/all.html" --pdf > "$WORK/all.log" 2>&1 || {
    echo "report: mountopt report --pdf failed:" >&2; cat "$WORK/all.log" >&2; exit 1; }
if [ -s "$WORK/all.pdf" ] && $CHECK "$WORK/all.html" analyze optimize robust vehicle; then
    echo "  ok   mountopt report --pdf wrote $(python3 -c "
import re,sys; print(len(re.findall(rb'/Type\s*/Page(?![a-zA-Z])', open(sys.argv[1],'rb').read())))" "$WORK/all.pdf") PDF pages"
    PASSED=$((PASSED + 1))
else
    FAILED=$((FAILED + 1))
fi

echo "report: $PASSED passed, $FAILED failed"
[ "$FAILED" = 0 ]
