#!/usr/bin/env bash
# The report's browser test: writes the sample report, opens it in headless
# Chromium, and fails when the page has a console error, loads anything, or
# has an empty figure. Then checks that the checker itself catches a
# console error and an empty figure, on broken copies of the report.
# Needs chromium (tests/report/install.sh); without it this fails, it does
# not skip.
#
#   bash tests/report/run.sh [OUT-DIR]      (default target/report-test)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-target/report-test}
rm -rf "$out"
mkdir -p "$out"

if ! command -v chromium >/dev/null 2>&1; then
    echo "chromium is missing: run tests/report/install.sh (CARROT_CI=${CARROT_CI:-} CI=${CI:-})" >&2
    echo "report: 0 passed, 1 failed"
    exit 1
fi

cargo run --quiet --locked -p carrot-plot --example sample_report -- "$out"

passed=0
failed=0
expect() { # expect pass|fail NAME FILE
    local want=$1 name=$2 file=$3 got
    if python3 tests/report/check.py "$file" "${file%.html}.png" > "${file%.html}.log" 2>&1; then got=pass; else got=fail; fi
    sed 's/^/    /' "${file%.html}.log"
    if [ "$got" = "$want" ]; then
        echo "ok: $name"
        passed=$((passed + 1))
    else
        echo "FAILED: $name (the check said $got, expected $want)"
        failed=$((failed + 1))
    fi
}

expect pass "the sample report renders with no console error and every figure drawn" "$out/report.html"

python3 - "$out" <<'PY'
import re, sys
out = sys.argv[1]
html = open(out + "/report.html", encoding="utf-8").read()
# a page that logs a console error
open(out + "/broken-console.html", "w", encoding="utf-8").write(
    html.replace("</body>", "<script>console.error('deliberate')</script></body>", 1))
# a policy map whose SVG is emptied
def empty(m):
    return m.group(1) + '<svg xmlns="http://www.w3.org/2000/svg" width="600" height="400"></svg>'
emptied, n = re.subn(r'(<figure class="carrot-figure" data-kind="policy-map">)<svg.*?</svg>', empty, html, count=1, flags=re.S)
assert n == 1, "no policy map to empty"
open(out + "/broken-figure.html", "w", encoding="utf-8").write(emptied)
PY
expect fail "a console error fails the check" "$out/broken-console.html"
expect fail "an empty policy map fails the check" "$out/broken-figure.html"

echo "screenshot: $out/report.png"
echo "report: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
