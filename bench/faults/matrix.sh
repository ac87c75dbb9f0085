#!/usr/bin/env bash
# The device fault matrix (issue #29, docs/faults.md "Device fault matrix"): one eye-to-hand run of
# the simulated cell per timed device fault, each hitting part 2 in the phase named (the times come
# from the fault-free run of the same seed, first row), then one table row per run: what each part
# ended as, parts fed and recorded (a part missing from summary.json is lost), safety stops, and
# the time to recover: from the fault's end (its time for an event) until the cell is ready for
# the next part (the part being handled then is finished: the arm back, the belt running again),
# and the outcome of that next part.
#
#   bench/faults/matrix.sh [BUILD_DIR] [OUT_DIR]     (defaults: build, runs/faults_matrix)
#   TABLE_ONLY=1 bench/faults/matrix.sh ...          (the table of runs already made)
#
# Runs at nice 10; about a minute of wall time per run on the 2-core Debian 12 VM.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$here/build}
out=${2:-$here/runs/faults_matrix}
tp=$build/bin/trackpick
parts=5
seed=1
mkdir -p "$out"

# name | scenario | spec | fault end [s] (cell time) | what it hits. Eye to hand, part 2: arrives
# at 17.1 s, tracked 19.6-21.9 s (grasp closes at about 21.3 s); the webcam is the eye-in-hand
# cell's tracking camera (the eye-to-hand cell uses it for the grasp check only, off by default).
rows=(
  "none|eye-to-hand|none|0|fault-free reference"
  "kinect_stop|eye-to-hand|kinect_stop=17/3|20|the Kinect silent from before part 2 arrives until after its look"
  "kinect_lost|eye-to-hand|kinect_stop=17/600|617|the Kinect stops for good before part 2 arrives"
  "gripper_silent|eye-to-hand|gripper_silent=21/2|23|no gripper answer when part 2's grasp closes (mid-track)"
  "gripper_fault|eye-to-hand|gripper_fault=21|21|a gripper fault code just before part 2's grasp closes"
  "encoder_glitch|eye-to-hand|encoder_glitch=20.5/500|20.5|the encoder jumps 500 counts (5 cm) while part 2 is tracked"
  "belt_step|eye-to-hand|belt_step=20.5/1.3|20.5|the belt 30 % faster from mid-track of part 2 on"
  "belt_step_down|eye-to-hand|belt_step=20.5/0.7|20.5|the belt 30 % slower from mid-track of part 2 on"
  "arm_link|eye-to-hand|arm_link=20.5/0.5|21|the arm's link lost for 0.5 s mid-track of part 2"
  "safety_stop|eye-to-hand|safety_stop=20.5|20.5|the safety stop input trips mid-track of part 2"
  "none_eih|eye-in-hand|none|0|fault-free reference (eye in hand)"
  "webcam_stop|eye-in-hand|webcam_stop=20/5|25|the wrist webcam silent for 5 s (eye in hand)"
)

for row in "${rows[@]}"; do
  [[ -n "${TABLE_ONLY:-}" ]] && break
  IFS='|' read -r name scenario spec _ _ <<<"$row"
  echo "== $name ($scenario, $spec)" >&2
  nice -n 10 "$tp" run --scenario "$scenario" --parts "$parts" --seed "$seed" --no-report \
    --record-rate 0 --faults "$spec" --out "$out/$name" >"$out/$name.log" 2>&1 ||
    echo "   exit code $? (see $out/$name.log)" >&2
done

python3 - "$out" "${rows[@]}" <<'EOF'
import json, os, sys
out, rows = sys.argv[1], sys.argv[2:]
print("| fault | scenario | spec | what it hits | outcomes of parts 1-5 | fed / recorded / lost | safety stops | ready after | next part |")
print("|---|---|---|---|---|---|---|---|---|")
for row in rows:
    name, scenario, spec, end, what = row.split("|")
    path = os.path.join(out, name, "summary.json")
    try:
        s = json.load(open(path))
    except Exception as e:  # no or broken summary: the fault was not survived
        print(f"| {name} | {scenario} | `{spec}` | {what} | no valid summary ({e}) | - | - | - | - |")
        continue
    parts = s["parts"]
    outcomes = []
    for p in parts:
        o = p["outcome"]
        if o != "placed_correct":
            o += f" ({p.get('cause', '')})"
        outcomes.append(o)
    fed = s["parts_fed"]
    lost = fed - len(parts)
    end = float(end)
    ready, nxt = "-", "-"
    if spec != "none":
        # the part being handled when the fault ended, then the next one
        done = [i for i, p in enumerate(parts) if p["arrival_s"] + p["cycle_s"] >= end]
        if done and parts[done[0]]["arrival_s"] >= end:  # the cell waited for a part: ready
            ready, nxt = "0.0 s", parts[done[0]]["outcome"]
        elif done:
            p = parts[done[0]]
            ready = f"{p['arrival_s'] + p['cycle_s'] - end:.1f} s"
            nxt = parts[done[0] + 1]["outcome"] if done[0] + 1 < len(parts) else "(run ended)"
        else:
            ready = "not within the run"
    stop = f"; stopped: {s['stop_reason']}" if s.get("stop_reason") else ""
    print(f"| {name} | {scenario} | `{spec}` | {what} | {', '.join(outcomes)}{stop} | {fed} / {len(parts)} / {lost} "
          f"| {s['safety_stops']} | {ready} | {nxt} |")
EOF
