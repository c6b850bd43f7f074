#!/usr/bin/env bash
# The runner end to end on a golden that a change has moved: the kernel demo's golden
# copied, one figure raised by 20 % and one traced signal scaled by 1.2. The runner must
# exit non-zero, name both in FAIL rows, and write the report's overlay PNG; on the
# untouched copy it must pass.
#   moved_golden.sh <sotvsa> <scratch_dir>
set -euo pipefail
sotvsa="$1"
dir="$2"
rm -rf "$dir"
mkdir -p "$dir/intact" "$dir/moved"
mkdir -p "$dir/intact/demo_filter" "$dir/moved/demo_filter"
cp tests/regress/golden/demo_filter/* "$dir/intact/demo_filter/"
cp tests/regress/golden/demo_filter/* "$dir/moved/demo_filter/"
# x_end * 1.2 in the metrics; filter.x[0] (its value and tube columns) * 1.2 in the trace.
awk -F, -v OFS=, '$1 == "x_end" { $2 = $2 * 1.2 } { print }' "$dir/intact/demo_filter/metrics.csv" \
  > "$dir/moved/demo_filter/metrics.csv"
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) scaled[i] = index($i, "filter.x[0]") == 1 }
                  NR > 1 { for (i = 1; i <= NF; i++) if (scaled[i]) $i = sprintf("%.10g", $i * 1.2) } { print }' \
  "$dir/intact/demo_filter/trace.csv" > "$dir/moved/demo_filter/trace.csv"

"$sotvsa" scripts/regress/run.lua --golden "$dir/intact" --out "$dir/run_intact" demo_filter > "$dir/intact.log" 2>&1 \
  || { cat "$dir/intact.log"; echo "FAIL: the runner fails on its own golden"; exit 1; }
echo "ok: the intact golden passes"
if "$sotvsa" scripts/regress/run.lua --golden "$dir/moved" --out "$dir/run_moved" demo_filter > "$dir/moved.log" 2>&1; then
  cat "$dir/moved.log"; echo "FAIL: the runner passed a golden moved by 20 %"; exit 1
fi
echo "ok: the moved golden fails"
grep -E '^demo_filter +x_end .*FAIL' "$dir/moved.log" > /dev/null || { cat "$dir/moved.log"; echo "FAIL: no FAIL row for x_end"; exit 1; }
grep -E '^demo_filter +filter.x\[0\] .*FAIL' "$dir/moved.log" > /dev/null \
  || { cat "$dir/moved.log"; echo "FAIL: no FAIL row for filter.x[0]"; exit 1; }
grep -E '^demo_filter +ref.out\[0\] .*pass' "$dir/moved.log" > /dev/null \
  || { cat "$dir/moved.log"; echo "FAIL: the untouched signal did not pass"; exit 1; }
echo "ok: the table names the moved figure and signal, and passes the untouched one"
[ -s "$dir/run_moved/report/demo_filter.png" ] || { echo "FAIL: no report PNG"; exit 1; }
grep -q "demo_filter.png" "$dir/run_moved/report/index.html" || { echo "FAIL: the index does not show the PNG"; exit 1; }
echo "ok: the report has the overlay PNG and the index shows it"
