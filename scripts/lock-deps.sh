#!/usr/bin/env bash
# Regenerate constraints.txt, the lock file of the tested dependency set (see its header).
#
#   bash scripts/lock-deps.sh                  # fresh venv, newest releases allowed by pyproject.toml
#   bash scripts/lock-deps.sh --from-venv DIR  # freeze an existing venv instead (e.g. .venv)
#
# Default: builds a fresh venv in a temporary directory, installs `.[dev]` from this checkout
# unpinned (only pyproject.toml's lower bounds apply, so pip takes the newest releases that satisfy
# them) and writes the freeze of designcalc's dependency closure (runtime + dev extra, transitive
# included, designcalc itself left out) to constraints.txt. Then run the tests (bash .ci/run) and
# commit the new constraints.txt only if they pass. PYTHON selects the interpreter (python3).
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"
python="${PYTHON:-python3}"

venv=""
tmp=""
cleanup() { if [ -n "$tmp" ]; then rm -rf "$tmp"; fi; }
trap cleanup EXIT
if [ "${1:-}" = "--from-venv" ]; then
  venv="$(cd "${2:?--from-venv needs a directory}" && pwd)"
  source_note="pip freeze of the existing venv ${2} (designcalc[dev] installed)"
else
  tmp="$(mktemp -d "${TMPDIR:-/tmp}/designcalc-lock.XXXXXX")"
  venv="$tmp/venv"
  echo "lock-deps: fresh venv in $venv, pip install -e '.[dev]' (unpinned)"
  "$python" -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  "$venv/bin/python" -m pip install --quiet -e "$repo[dev]"
  source_note="pip freeze of a fresh venv after an unpinned pip install -e '.[dev]'"
fi

# The freeze, restricted to the packages designcalc[dev] needs (walks the installed metadata, so a
# package installed by hand into a --from-venv venv is left out), sorted case-insensitively.
"$venv/bin/python" - "$repo/constraints.txt" "$source_note" <<'PY'
import platform, sys
from datetime import date
from importlib.metadata import distributions
from packaging.markers import default_environment
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

out, source_note = sys.argv[1], sys.argv[2]
dists = {canonicalize_name(d.metadata["Name"]): d for d in distributions()}
extras_of = {}
todo = [("designcalc", {"dev"})]
while todo:
    name, extras = todo.pop()
    key = canonicalize_name(name)
    if key not in dists:
        sys.exit(f"lock-deps: {name} is required but not installed")
    if key in extras_of and extras <= extras_of[key]:
        continue
    extras_of[key] = extras_of.get(key, set()) | extras
    for line in dists[key].requires or []:
        req = Requirement(line)
        envs = [dict(default_environment(), extra=e) for e in ["", *sorted(extras_of[key])]]
        if req.marker is None or any(req.marker.evaluate(env) for env in envs):
            todo.append((req.name, set(req.extras)))
pins = sorted(
    (f"{dists[k].metadata['Name']}=={dists[k].version}" for k in extras_of if k != "designcalc"),
    key=str.lower,
)
header = f"""\
# constraints.txt: the lock file of designcalc's tested dependency set.
# Exact pins (==) of every package, direct and transitive, that designcalc and its dev extra
# need (designcalc itself is not listed), as tested on Linux {platform.machine()}, CPython {platform.python_version()}.
#
#   pip install -c constraints.txt -e '.[dev]'          # development, CI, README quick start
#   pip install -c constraints.txt dist/designcalc-*.whl  # a wheel (scripts/wheel-smoke.sh)
#
# Library users are not bound by it: pyproject.toml keeps lower bounds only, and CI also runs the
# suite at the latest releases (unpinned install; see .ci/run).
# Produced by scripts/lock-deps.sh on {date.today().isoformat()} from the
# {source_note},
# restricted to designcalc[dev]'s dependency closure.
# Regenerate: bash scripts/lock-deps.sh (fresh venv, newest releases allowed by pyproject.toml's
# lower bounds), run bash .ci/run, and commit this file if it passes.
"""
with open(out, "w") as f:
    f.write(header)
    f.write("\n".join(pins) + "\n")
print(f"lock-deps: wrote {len(pins)} pins to {out}")
PY
