#!/usr/bin/env bash
# Are this checkout's outputs byte-identical to those of another revision? For refactors that
# must not change behaviour (issue 21). Flies, with each revision's own binaries: the nominal,
# nominal-sensors with the paper's law and the IIP ignition, faults-mix, and the smoke campaign;
# then cmp's every telemetry.csv, runs.csv, campaign.json and campaign-id.json, and compares
# each summary.json with the fields that differ between two runs of one seed taken out (pids,
# run id, wall time, its ratio, timing).
#
# Usage: tools/same-outputs.sh BASE_REV [WORK_DIR]   (about 10 min for a cold build of BASE_REV)
# Exit 0 identical, 1 a difference (listed), 2 usage or build failure.
set -u
base=${1:?usage: tools/same-outputs.sh BASE_REV [WORK_DIR]}
work=${2:-$(mktemp -d /tmp/same-outputs.XXXXXX)}
here=$(cd "$(dirname "$0")/.." && pwd)
command -v jq >/dev/null || { echo "same-outputs: jq is needed (apt-get install jq)" >&2; exit 2; }

fly() { # BIN_DIR OUT_DIR, from a checkout (config/ is read relative to it)
  local bin=$1 out=$2
  rm -rf "$out"; mkdir -p "$out"
  "$bin/plant" run config/nominal.toml --out "$out/nominal" --run-id so-nom-$$ >/dev/null &&
  "$bin/plant" run config/nominal-sensors.toml --guidance paper --ignition iip \
    --out "$out/sensors-paper-iip" --run-id so-sen-$$ >/dev/null &&
  { "$bin/plant" run config/faults-mix.toml --out "$out/faults-mix" --run-id so-flt-$$ >/dev/null || true; } &&
  "$bin/plant" campaign run config/campaign-smoke.toml --out "$out/smoke" >/dev/null
}

git -C "$here" worktree add -f --detach "$work/base" "$base" >/dev/null || exit 2
trap 'git -C "$here" worktree remove --force "$work/base" >/dev/null 2>&1' EXIT
(cd "$work/base" && CARGO_TARGET_DIR="$work/target" cargo build --release --workspace --bins -q) || exit 2
(cd "$here" && cargo build --release --workspace --bins -q) || exit 2
(cd "$work/base" && fly "$work/target/release" "$work/out-base") || { echo "same-outputs: $base did not fly" >&2; exit 2; }
(cd "$here" && fly "$here/target/release" "$work/out-here") || { echo "same-outputs: this checkout did not fly" >&2; exit 2; }

status=0
for f in nominal/telemetry.csv sensors-paper-iip/telemetry.csv faults-mix/telemetry.csv \
         smoke/runs.csv smoke/campaign.json smoke/campaign-id.json; do
  if cmp -s "$work/out-base/$f" "$work/out-here/$f"; then echo "identical  $f"; else echo "DIFFERENT  $f"; status=1; fi
done
volatile='del(.fsw_pid, .plant_pid, .run_id, .wall_time_s, .sim_to_wall_ratio, .timing)'
for r in nominal sensors-paper-iip faults-mix; do
  if cmp -s <(jq "$volatile" "$work/out-base/$r/summary.json") <(jq "$volatile" "$work/out-here/$r/summary.json"); then
    echo "identical  $r/summary.json (but pids, run id, wall time, timing)"
  else
    echo "DIFFERENT  $r/summary.json"; status=1
  fi
done
echo "outputs in $work/out-base and $work/out-here"
exit $status
