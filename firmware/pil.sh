#!/usr/bin/env bash
# Processor in the loop (DESIGN §14, firmware/README.md): the firmware flies the plant closed
# loop under QEMU (`plant run --fsw-target qemu`, lockstep over named pipes), and its
# telemetry.csv must be byte-identical (`cmp`) to the host fsw's lockstep run of the same
# scenario and seed. Two whole missions: the nominal (baseline guidance, timed ignition,
# ideal sensors) and the realistic sensors flown with the paper's guidance and the IIP
# ignition. Each must end cut off, tether cut, both impacts in the window. Prints the PIL speed
# against real time and the target's instruction counts. Needs the workspace's
# target/release/plant and fsw, and firmware/ built (firmware/ci.sh builds it).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
plant="$root/target/release/plant"
work="$(mktemp -d -t fsw-pil-XXXXXX)"
fail() { echo "pil: FAIL: $*" >&2; exit 1; }

[[ -x "$plant" ]] || fail "$plant missing: cargo build --release --workspace --bins"
(cd "$here" && cargo build --release --quiet) || fail "firmware build"

field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

i=0
while IFS= read -r case; do
    i=$((i + 1))
    # shellcheck disable=SC2086
    set -- $case
    echo "pil: $case"
    "$plant" run "$root/$1" "${@:2}" --out "$work/host-$i" >"$work/host-$i.log" 2>&1 ||
        { cat "$work/host-$i.log" >&2; fail "host run of $case"; }
    "$plant" run "$root/$1" "${@:2}" --fsw-target qemu --out "$work/pil-$i" >"$work/pil-$i.log" 2>&1 ||
        { cat "$work/pil-$i.log" "$work/pil-$i/target-console.txt" >&2; fail "PIL run of $case"; }
    cmp "$work/host-$i/telemetry.csv" "$work/pil-$i/telemetry.csv" ||
        fail "$case: the PIL telemetry.csv differs from the host's"
    # The check can fail: one byte flipped in a copy is seen.
    cp "$work/pil-$i/telemetry.csv" "$work/flipped.csv"
    printf 'X' | dd of="$work/flipped.csv" bs=1 seek=5000 conv=notrunc status=none
    if cmp -s "$work/host-$i/telemetry.csv" "$work/flipped.csv"; then
        fail "cmp did not see a flipped byte"
    fi
    s="$work/pil-$i/summary.json"
    outcome=$(field "$s" "d['outcome']")
    [[ "$outcome" == "cut_off_and_tether_cut" ]] || fail "$case: outcome $outcome"
    [[ $(field "$s" "d['impact_in_window']") == "True" ]] || fail "$case: impacts not in the window"
    [[ $(field "$s" "d['target']['exit_status']") == "0" ]] || fail "$case: firmware status"
    rows=$(($(wc -l <"$work/pil-$i/telemetry.csv") - 1))
    echo "pil: PASS $case: telemetry.csv identical to the host's ($rows cycles), $outcome," \
        "both in the window; $(field "$s" "'%.1f s wall, %.0fx real time' % (d['wall_time_s'], d['sim_to_wall_ratio'])");" \
        "target instructions: $(field "$s" "'worst minor %d, worst guidance %d, mean %d' % (d['target']['worst_minor_instructions'], d['target']['worst_guidance_instructions'], d['target']['mean_instructions'])")"
done <<'CASES'
config/nominal.toml
config/nominal-sensors.toml --guidance paper --ignition iip
CASES
rm -rf "$work"
