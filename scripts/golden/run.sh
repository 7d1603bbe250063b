#!/usr/bin/env bash
# Byte-identity check of every shipped example's outputs against the committed reference
# in tests/golden/ (issue "Architecture": a change of shape must not change results).
#
#   bash scripts/golden/run.sh [--mountopt BIN] [--update]
#
# Runs each command on the shipped examples with fixed seeds into a scratch directory,
# drops the one field that is not a result (summary.json's wall_seconds), and compares
# every file byte for byte with tests/golden/. Exit 1 on any difference (a diff is
# printed); --update rewrites the reference instead (do that only for an intended change
# of results, and say why in the commit).
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=target/release/mountopt
UPDATE=0
while [ $# -gt 0 ]; do
    case "$1" in
        --mountopt) BIN="$2"; shift 2 ;;
        --update) UPDATE=1; shift ;;
        *) echo "usage: $0 [--mountopt BIN] [--update]" >&2; exit 2 ;;
    esac
done
[ -x "$BIN" ] || { echo "golden: $BIN not found (cargo build --release first)" >&2; exit 2; }
REF=tests/golden
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
OUT="$WORK/out"
mkdir -p "$OUT"

run() { # name, then the command's arguments (without --out)
    local name="$1"; shift
    "$BIN" "$@" --out "$OUT/$name" > "$OUT/$name.stdout" 2> "$WORK/$name.stderr" || {
        echo "golden: '$BIN $*' failed:" >&2; cat "$WORK/$name.stderr" >&2; exit 1; }
    rm -f "$OUT/$name.stdout"
}

for p in problems/*.toml; do
    run "analyze-$(basename "$p" .toml)" analyze "$p"
done
for p in thesis-stiffness thesis-layout thesis-mirror thesis-catalogue thesis-robust-opt thesis-vehicle-optimize dynamic-mounts i3-transverse; do
    run "optimize-$p" optimize "problems/$p.toml" --seed 0 --quiet
done
run robust-mc robust problems/thesis-robust.toml --samples 20000 --seed 3 --quiet
run robust-lhs robust problems/thesis-robust.toml --samples 4096 --method lhs --seed 5 --quiet
run robust-shard robust problems/thesis-robust.toml --samples 20000 --seed 3 --shard 1/3 --quiet
run robust-load-cases robust problems/load-cases-robust.toml --samples 4096 --seed 1 --quiet
run vehicle vehicle problems/vehicle.toml --stages
run vehicle-optimize vehicle problems/thesis-vehicle-optimize.toml
run response-i3 response problems/i3-transverse.toml

# What is not a result: the wall time, the checkpoint's and run's own bookkeeping.
find "$OUT" -name summary.json | while read -r f; do
    python3 - "$f" <<'PY'
import json, sys
path = sys.argv[1]
text = open(path).read()
data = json.loads(text)
data.pop("wall_seconds", None)
open(path, "w").write(json.dumps(data, indent=1, sort_keys=True) + "\n")
PY
done
find "$OUT" \( -name checkpoint.json -o -name run.json \) -delete

if [ "$UPDATE" = 1 ]; then
    rm -rf "$REF"
    mkdir -p "$(dirname "$REF")"
    cp -r "$OUT" "$REF"
    echo "golden: reference updated ($(find "$REF" -type f | wc -l) files)"
    exit 0
fi
if diff -r "$REF" "$OUT" > "$WORK/diff"; then
    echo "golden: $(find "$OUT" -type f | wc -l) output files byte-identical to $REF"
else
    echo "golden: outputs differ from $REF:" >&2
    head -200 "$WORK/diff" >&2
    echo "golden: files that differ or are new:" >&2
    grep -E "^(diff|Only in)" "$WORK/diff" >&2
    exit 1
fi
