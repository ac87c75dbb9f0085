#!/usr/bin/env bash
# Recognition on procedurally varied parts (issue #27, docs/parts.md "Recognition of generated
# parts"): writes the part set with tools/make-part, builds its model DB and runs
# `trackpick eval recognition` on synthetic belt scenes of it.
#
#   bench/recognition/generated_set.sh [BUILD_DIR] [OUT_DIR] [SCENES] [SET]
#     defaults: build, runs/recognition_set, 200, wide
#     SET: base (the twenty types of 10-114 mm: five each of plates, pins, brackets and channels,
#          seeds 11-15, the plate of seed 11 replaced by seed 17's) or wide (those and seven more
#          from 11 to 160 mm: two small pins and five large parts, scaled with --scale)
#
# Prints the eval's table; OUT_DIR/eval.json holds the report with every miss (scene, true stable
# pose, outcome, the detection matched to it). Runs at nice 10; the 200 scenes of the wide set
# take about two minutes of wall time on the 2-core Debian 12 VM.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$here/build}
out=${2:-$here/runs/recognition_set}
scenes=${3:-200}
set_name=${4:-wide}
tp=$build/bin/trackpick
mk=$here/tools/make-part
[ -x "$tp" ] || { echo "generated_set.sh: $tp not built (cmake --build $build --target trackpick)" >&2; exit 2; }
case "$set_name" in base | wide) ;; *) echo "generated_set.sh: SET '$set_name': base or wide" >&2; exit 2 ;; esac
rm -rf "$out/models" "$out/db"
mkdir -p "$out/models"
for kind in plate pin bracket channel; do
  for seed in 11 12 13 14 15; do
    s=$seed
    [ "$kind" = plate ] && [ "$seed" = 11 ] && s=17  # plate seed 11 is 7 mm thick: seed 17's
    "$mk" "$kind" --seed "$s" --out "$out/models/$kind$s.stl" >/dev/null
  done
done
if [ "$set_name" = wide ]; then
  # name | kind | seed | scale
  for row in "small_pin20|pin|20|0.4" "small_pin31|pin|31|0.4" "large_plate25|plate|25|1.14" \
             "large_channel21|channel|21|1.3" "large_bracket23|bracket|23|1.4" \
             "large_pin31|pin|31|1.5" "large_plate21|plate|21|1.35"; do
    IFS='|' read -r name kind seed scale <<<"$row"
    "$mk" "$kind" --seed "$seed" --scale "$scale" --out "$out/models/$name.stl"
  done
fi
nice -n 10 "$tp" build-db --models "$out/models" --units mm --out "$out/db" 2>/dev/null | tail -1
nice -n 10 "$tp" eval recognition --db "$out/db/parts.db" --models "$out/models" --units mm \
  --scenes "$scenes" --seed 1 --json "$out/eval.json" 2>/dev/null
python3 - "$out/eval.json" <<'PY'
import collections, json, sys
r = json.load(open(sys.argv[1]))
by = collections.Counter()
for m in r["misses"]:
    why = m["outcome"]
    if why != "missed" and m["detections_near"] > 1:
        why += ", split (%d detections near)" % m["detections_near"]
    by[why] += 1
print("misses by outcome:", ", ".join("%s %d" % kv for kv in sorted(by.items())) or "none")
PY
