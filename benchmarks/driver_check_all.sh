#!/bin/bash
# `rrg driver check` against the reference driver (PyBullet) and each bad test driver of
# tests/backends/robot/robot_drivers.py (geometric): one JSON line per driver on stdout.
#     PY=.venv/bin/python benchmarks/driver_check_all.sh [OBJECT]
# The bad drivers get --timeout 2 (late-hello sleeps 3 s); the reference one the defaults.
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OBJECT=${1:-powerdrill}
export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH}
run_check() {  # $1 label, $2 extra check options, $3.. the driver's command
  local label=$1 options=$2; shift 2
  coproc DRV { exec "$@" 2>/dev/null; }
  read -r ready <&"${DRV[0]}"
  local addr out rc
  addr=$(echo "$ready" | $PY -c 'import json,sys; print(json.load(sys.stdin)["listening"])')
  out=$($PY -m rrg_cli driver check "$addr" --object "$OBJECT" $options --json 2>/dev/null)
  rc=$?
  echo "{\"driver\": \"$label\", \"exit\": $rc, \"result\": $out}"
  kill "$DRV_PID"; wait "$DRV_PID" 2>/dev/null
}
run_check reference-pybullet "" $PY -m rrg_cli driver serve --sim pybullet --object "$OBJECT" --listen 127.0.0.1:0 --json
for kind in wrong-version other-config missing-field late-hello not-json forgetful; do
  run_check "$kind" "--timeout 2" $PY tests/backends/robot/robot_drivers.py "$kind" --object "$OBJECT"
done
