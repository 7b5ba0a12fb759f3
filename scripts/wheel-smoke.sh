#!/usr/bin/env bash
# Smoke test of a wheel install outside the source tree (called by .ci/run; runs on its own too).
#
# Builds designcalc's wheel from this checkout (pip wheel --no-deps, no new dependencies), checks
# that it carries the package data (every file of the top-level templates/ directory, as
# designcalc/templates/: case templates of 'designcalc new' and report templates; run-up formula
# regions; output unit tables) and nothing for <prefix>/share, installs it with constraints.txt into
# a fresh venv in a temporary directory outside the repository, and from a temporary working
# directory outside the repository runs that venv's designcalc: new (a case from every template
# and one with --curve breakpoints, each loaded back), report of the new sdof-step case
# (report.html + report.pdf), simulate, and diagnose on a "measured" record made from the
# simulation (excitation renamed to torque, seeded noise on omega).
# Every temporary directory is removed on exit. PYTHON selects the interpreter (python3).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
python="${PYTHON:-python3}"
case_file="$repo/cases/krak2016-single.toml"

work="$(mktemp -d "${TMPDIR:-/tmp}/designcalc-wheel-smoke.XXXXXX")"
trap 'rm -rf "$work"' EXIT
case "$work/" in
  "$repo"/*) echo "wheel-smoke: temporary directory $work is inside the repository; set TMPDIR" >&2; exit 1 ;;
esac
fail() { echo "wheel-smoke: FAILED: $*" >&2; exit 1; }
step() { echo "wheel-smoke: [${SECONDS}s] $*"; }

# 1. The wheel, built from a copy of the checkout's files (tracked and untracked, minus what
# .gitignore ignores), so a stale build/ or *.egg-info in the tree cannot leak into it and nothing
# is written into the tree.
mkdir -p "$work/src" "$work/dist"
if git -C "$repo" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  (cd "$repo" && git ls-files -z --cached --others --exclude-standard \
    | while IFS= read -r -d '' f; do if [ -e "$f" ]; then printf '%s\0' "$f"; fi; done \
    | tar --null -T - -cf -) | tar -xf - -C "$work/src"
else
  tar -C "$repo" --exclude='./.venv*' --exclude=./build --exclude=./dist --exclude=./out \
    --exclude='*.egg-info' --exclude=__pycache__ -cf - . | tar -xf - -C "$work/src"
fi
step "pip wheel --no-deps"
"$python" -m pip wheel --quiet --no-deps -w "$work/dist" "$work/src"
wheels=("$work"/dist/designcalc-*.whl)
[ "${#wheels[@]}" -eq 1 ] && [ -f "${wheels[0]}" ] || fail "expected one designcalc wheel in $work/dist"
wheel="${wheels[0]}"
step "built $(basename "$wheel")"

# 2. The wheel's contents: every file of the top-level templates/ directory is in it as
# designcalc/templates/..., every formula-regions and unit-table file as package data, and there is
# no data file for <prefix>/share/designcalc.
"$python" - "$wheel" "$repo" <<'PY'
import glob, os, sys, zipfile
wheel, repo = sys.argv[1], sys.argv[2]
names = set(zipfile.ZipFile(wheel).namelist())
templates = sorted(os.path.relpath(p, repo) for p in glob.glob(os.path.join(repo, "templates", "**"), recursive=True)
                   if os.path.isfile(p))
expected = sorted(
    [os.path.relpath(p, repo)
     for pattern in ("designcalc/runup/formula_regions.json", "designcalc/files/output_units.json")
     for p in glob.glob(os.path.join(repo, pattern))]
    + ["designcalc/" + t for t in templates]  # templates/X/Y is installed as designcalc/templates/X/Y
)
problems = []
for kind, suffixes in (("cases", (".toml",)), ("report", (".j2", ".css"))):
    for suffix in suffixes:
        if not any(t.startswith(f"templates/{kind}/") and t.endswith(suffix) for t in templates):
            problems.append(f"no templates/{kind}/*{suffix} in the source tree")
for data in ("designcalc/runup/formula_regions.json", "designcalc/files/output_units.json"):
    if data not in expected:
        problems.append(f"no {data} in the source tree")
problems += [f"missing from the wheel: {e}" for e in expected if e not in names]
problems += [f"data file in the wheel: {n}" for n in sorted(names) if ".data/data/" in n or "/share/" in n]
for p in problems:
    print("wheel-smoke:", p, file=sys.stderr)
if problems:
    sys.exit(1)
print(f"wheel-smoke: package data present: {', '.join(expected)}")
PY

# 3. A fresh venv outside the repository, the wheel installed with the lock file.
step "fresh venv outside the repository, pip install -c constraints.txt <wheel>"
"$python" -m venv "$work/venv"
venv_python="$work/venv/bin/python"
"$venv_python" -m pip install --quiet --upgrade pip
"$venv_python" -m pip install --quiet -c "$repo/constraints.txt" "$wheel"
if [ -e "$work/venv/share/designcalc" ]; then
  fail "files installed under <prefix>/share/designcalc: $(find "$work/venv/share/designcalc" | head)"
fi

# 4. The CLI from a working directory outside the repository, with nothing pointing at the source.
mkdir -p "$work/cwd"
cd "$work/cwd"
unset PYTHONPATH
export MPLBACKEND=Agg
"$venv_python" - "$repo" <<'PY'
import os, sys
import designcalc
where = os.path.realpath(designcalc.__file__)
if where.startswith(os.path.realpath(sys.argv[1]) + os.sep):
    sys.exit(f"wheel-smoke: designcalc imported from the source tree: {where}")
print(f"wheel-smoke: designcalc imported from {where}")
PY
dc="$work/venv/bin/designcalc"

step "designcalc new KIND for every template kind (the templates of the installed wheel)"
for kind in sdof-step chain runup-sdof rig-sizing; do
  "$dc" new "$kind" --out "$work/new-$kind.toml" >/dev/null
  "$venv_python" -c 'import sys; from designcalc.app import load_case; load_case(sys.argv[1])' \
    "$work/new-$kind.toml" || fail "designcalc new $kind wrote a case that does not load"
done
"$dc" new sdof-step --curve breakpoints --out "$work/new-breakpoints.toml" >/dev/null
"$venv_python" -c 'import sys; from designcalc.app import load_case; load_case(sys.argv[1])' \
  "$work/new-breakpoints.toml" || fail "designcalc new sdof-step --curve breakpoints wrote a case that does not load"

step "designcalc report of the new sdof-step case (the report templates of the installed wheel)"
"$dc" report "$work/new-sdof-step.toml" --out "$work/report"
for f in report.html report.pdf; do
  [ -s "$work/report/$f" ] || fail "designcalc report wrote no $f"
done

step "designcalc simulate cases/krak2016-single.toml"
"$dc" simulate "$case_file" --out "$work/sim"
[ -s "$work/sim/timeseries.csv" ] || fail "designcalc simulate wrote no timeseries.csv"
"$venv_python" -c '
import sys, numpy as np, pandas as pd
ts = pd.read_csv(sys.argv[1])
ts.columns = [c.split(" [")[0] for c in ts.columns]  # the header has the units: "t [s]" -> "t"
rng = np.random.default_rng(20160)
m = ts[["t", "omega", "excitation"]].rename(columns={"excitation": "torque"})
m["omega"] += rng.normal(0.0, 0.01 * m["omega"].std(), len(m))
m.to_csv(sys.argv[2], index=False)
' "$work/sim/timeseries.csv" "$work/measured.csv"

step "designcalc diagnose cases/krak2016-single.toml --measured <simulated record with noise>"
"$dc" diagnose "$case_file" --measured "$work/measured.csv" --out "$work/diag"
for f in diagnosis.json diagnosis.html; do
  [ -s "$work/diag/$f" ] || fail "designcalc diagnose wrote no $f"
done
step "OK (wheel install outside the source tree: new, report, simulate, diagnose)"
