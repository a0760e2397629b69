#!/bin/bash
# The planner's table (docs/guide/results.md): one row per (scene, target, tol): the plan, verified, against the chart's cheapest within tol.
# Needs the charts in docs/ (quasiflex chart SCENE --out docs/C) and a release build.
echo "| scene | tolerance | choice | verified error (tip, attitude) | wall | the chart's cheapest within it | its wall, same run | plan / chart | planning |"
echo "|---|---|---|---|---:|---|---:|---:|---:|"
cd "$(dirname "$0")/.."
out_dir=$(mktemp -d)
for spec in "slew:slew-chart" "spinup_6:spinup-chart" "spacecraft_slew:spacecraft-chart"; do
  sc=${spec%%:*}; ch=${spec##*:}
  for on in tip attitude; do for tol in 1e-3 1e-6; do
    out=$(./target/release/quasiflex plan scenes/$sc.toml --tol $tol --on $on --verify --against docs/$ch/work_precision.csv --out $out_dir/$sc-$on-$tol.toml 2>/dev/null)
    choice=$(echo "$out" | grep '^choice:' | sed 's/^choice: //; s/ (estimated.*//')
    ver=$(echo "$out" | grep '^verified' | sed -E 's/.*tip error ([^ ]+) m, attitude error ([^ ]+) rad, wall ([^ ]+) ms.*/\1 m, \2 rad | \3 ms/')
    chart=$(echo "$out" | grep "^the chart's" | sed -E "s/^the chart's cheapest run within TOL: (.*) \(chart errors.*wall ([^ ]+) ms median.*plan \/ chart = ([^ ]+)$/\1 | \2 ms | \3/")
    planned=$(echo "$out" | grep '^planned in' | sed -E 's/^planned in ([^ ]+) s.*/\1 s/')
    if [ -z "$choice" ]; then choice="none: $(./target/release/quasiflex plan scenes/$sc.toml --tol $tol --on $on --out $out_dir/x.toml 2>&1 >/dev/null | grep '^error' | sed 's/.*: no candidate/no candidate/; s/;.*//')"; fi
    echo "| $sc | $on ≤ $tol | $choice | $ver | $chart | $planned |"
  done; done
done
