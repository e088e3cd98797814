#!/usr/bin/env bash
# Campaign throughput of this checkout against another revision, side by side in one window:
# the two fly the campaign in turn (A B A B ...), so a change of the machine's load hits both
# alike; each flies the campaign file of its own checkout (the same path in both), with the
# scenarios of that checkout. hyperfine runs all rounds of one command before the other's, which is why this loop is
# ours. Each round flies the whole campaign into a fresh directory with `--jobs 2`; the script
# prints each round's wall time and runs/min, the median of each side and their ratio, the load
# average and the CPU steal over the window, and whether the two runs.csv agree (cmp, then the
# columns both have).
#
# Usage: tools/campaign-speed.sh BASE_CHECKOUT BASE_BIN_DIR [CAMPAIGN] [ROUNDS] [WORK_DIR]
#   BASE_CHECKOUT a checkout of the other revision (`git worktree add /tmp/base REV`)
#   BASE_BIN_DIR  a directory holding its `plant` and `fsw` (e.g. its target/release after
#                 `cargo build --release --workspace --bins`)
#   CAMPAIGN      relative to each checkout, default config/campaign-footprint.toml;
#   ROUNDS        default 3
# Exit 0 measured (whatever the figures), 1 a flight failed, 2 usage.
set -u
usage="usage: tools/campaign-speed.sh BASE_CHECKOUT BASE_BIN_DIR [CAMPAIGN] [ROUNDS] [WORK_DIR]"
base_dir=${1:?$usage}
base_bin=${2:?$usage}
campaign=${3:-config/campaign-footprint.toml}
rounds=${4:-3}
work=${5:-$(mktemp -d /tmp/campaign-speed.XXXXXX)}
here=$(cd "$(dirname "$0")/.." && pwd)
[ -x "$base_bin/plant" ] && [ -x "$base_bin/fsw" ] || { echo "campaign-speed: no plant and fsw in $base_bin" >&2; exit 2; }
[ -x "$here/target/release/plant" ] || { echo "campaign-speed: build this checkout first (cargo build --release --workspace --bins)" >&2; exit 2; }
for d in "$base_dir" "$here"; do
  [ -f "$d/$campaign" ] || { echo "campaign-speed: no campaign file $d/$campaign" >&2; exit 2; }
done
mkdir -p "$work"

steal() { awk '/^cpu /{print $9}' /proc/stat; }
runs_of() { # OUT_DIR: rows of runs.csv (header excluded)
  echo $(($(wc -l <"$1/runs.csv") - 1))
}
fly() { # NAME CHECKOUT BIN_DIR ROUND
  local out="$work/$1-$4" t0 t1
  rm -rf "$out"
  t0=$(date +%s.%N)
  (cd "$2" && "$3/plant" campaign run "$campaign" --out "$out" --jobs 2) >"$out.log" 2>&1 || { echo "campaign-speed: $1 round $4 failed (see $out.log)" >&2; return 1; }
  t1=$(date +%s.%N)
  local n; n=$(runs_of "$out")
  awk -v a="$t0" -v b="$t1" -v n="$n" -v who="$1" -v r="$4" \
    'BEGIN { w = b - a; printf "%-5s round %d  %4d runs  %7.1f s  %6.1f runs/min\n", who, r, n, w, 60 * n / w }' | tee -a "$work/rounds.txt"
}

: >"$work/rounds.txt"
steal0=$(steal); start=$(date +%s)
read -r la0 _ </proc/loadavg
for r in $(seq 1 "$rounds"); do
  fly base "$base_dir" "$base_bin" "$r" || exit 1
  fly here "$here" "$here/target/release" "$r" || exit 1
done
read -r la1 _ </proc/loadavg
steal_s=$(( ($(steal) - steal0) / $(getconf CLK_TCK) ))
echo "window: $(($(date +%s) - start)) s, load average $la0 at the start, $la1 at the end, CPU steal $steal_s s (both CPUs)"
python3 - "$work/rounds.txt" <<'EOF'
import statistics, sys
rate = {}
for line in open(sys.argv[1]):
    f = line.split()
    rate.setdefault(f[0], []).append(float(f[-2]))
med = {who: statistics.median(v) for who, v in rate.items()}
for who, v in rate.items():
    print(f"{who:5} median {med[who]:.1f} runs/min over {len(v)} rounds ({', '.join(f'{x:.1f}' for x in v)})")
if med.get("base"):
    print(f"ratio here/base {med['here'] / med['base']:.2f}")
EOF

if cmp -s "$work/base-1/runs.csv" "$work/here-1/runs.csv"; then
  echo "runs.csv identical"
else
  # Added columns are allowed: compare the columns both files have, by name.
  python3 - "$work/base-1/runs.csv" "$work/here-1/runs.csv" <<'EOF'
import csv, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2])))
common = [c for c in a[0] if c in b[0]] if a and b else []
added = [c for c in (b[0] if b else []) if c not in (a[0] if a else [])]
diff = [(i, c) for i, (ra, rb) in enumerate(zip(a, b)) for c in common if ra[c] != rb[c]]
print(f"runs.csv: {len(a)} vs {len(b)} rows; columns added: {added or 'none'}; "
      f"{len(diff)} differing cells in the {len(common)} common columns" + (f", first {diff[:5]}" if diff else ""))
EOF
fi
echo "outputs in $work"
