#!/usr/bin/env bash
# Regenerate every committed output under results/ from the shipped problem files.
# Run from the repository root after `pip install .`:  bash results/regenerate.sh
# (add --with-identify to also re-run the chassis identification, several minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ "${1:-}" == "--with-identify" ]]; then
    for n in 3 4 6; do
        mountopt identify "problems/identify/paper-${n}cyl-chassis.toml" \
            --out "problems/paper-${n}cyl.toml" --report "results/identify/paper-${n}cyl.json"
    done
fi
mountopt solve problems/paper-4cyl-tra.toml --quiet --mode-shapes  # results/paper-4cyl-tra/
mountopt compare problems/paper-4cyl-tra.toml results/paper-4cyl-tra/paper-4cyl-tra.toml \
    --markdown results/paper-4cyl-tra/compare.md --csv results/paper-4cyl-tra/compare.csv
mountopt solve problems/all-constraints.toml --quiet         # results/all-constraints/
mountopt solve problems/loads-4cyl-tra.toml --quiet          # results/loads-4cyl-tra/
mountopt pareto problems/pareto-4cyl.toml --quiet             # results/pareto-4cyl-trade-off/
mountopt solve problems/robust-4cyl-tra.toml --quiet         # results/robust-4cyl-tra/ (10⁵-sample reliability ×2: minutes)
mountopt solve problems/robust-4cyl-geometry.toml --quiet    # results/robust-4cyl-geometry/ (rates, positions, angles; 2·10⁴-sample reliability ×2)
mountopt loads problems/loads-4cyl-tra.toml --out results/loads-4cyl-tra-baseline-loads >/dev/null
mountopt loads results/loads-4cyl-tra/loads-4cyl-tra.toml --out results/loads-4cyl-tra-optimum-loads >/dev/null
mountopt analyze problems/demo-4cyl-chassis.toml --coupling  # results/demo-4cyl-chassis/
mountopt study problems/study-4cyl-mounts.toml --quiet --executor serial  # results/study-4cyl-mounts/
mountopt study problems/study-4cyl-loads.toml --quiet --executor serial   # results/study-4cyl-loads/
# The hydraulic engine mount (issue 14, docs/frequency-dependent.md): tuned, then the baseline
# and the tuned mount analysed with K*(ω): complex modes, idle isolation, engine shake.
mountopt solve problems/hydro-4cyl.toml --quiet              # results/hydro-4cyl/
mountopt analyze problems/hydro-4cyl.toml --dynamic --out results/hydro-4cyl-baseline-dynamic >/dev/null
mountopt analyze results/hydro-4cyl/hydro-4cyl.toml --dynamic --out results/hydro-4cyl-optimum-dynamic >/dev/null
mountopt reproduce --quiet                                   # results/paper/
# results/browser/analysis-paper-4cyl-tra.png: the screenshot of the HTML report written by the
# real-browser test (needs chromium, chromium-driver and the browser extra; docs/figures.md)
MOUNTOPT_SCREENSHOT_DIR=results/browser python -m pytest -q tests/test_html_browser.py
