"""Fuzz test of the command line's input contract (hypothesis).

The shipped cases (``cases/*.toml``) and a measured record made from ``krak2016-single`` are
mutated (absurd and mistyped values, deleted and unknown keys, duplicated entries, byte edits;
dropped, renamed, gappy, constant, reversed, huge, empty and non-UTF-8 columns, odd file names)
and the verb that fits is run through ``designcalc.cli.main`` in a forked child of this warm
process (``tests/fuzz_harness.py``). Every run must:

* exit 0 or 2 (1 is an internal error, i.e. a bug; a signal is a crash);
* on exit 2, print exactly one non-empty line on stderr, starting with ``designcalc: error: ``;
* never print ``internal error``, ``Traceback`` or ``out of memory`` (an unbounded allocation:
  the child's address space is bounded to its size at the fork + 1.5 GiB);
* finish within the time bound (60 s for a case, 120 s for a diagnosis; a run that hits it is
  run once more before it counts, so that a stall of a busy machine is not a finding);
* leave its input files byte for byte unchanged, and its input directory without new files.

Warnings on stderr with exit 0 (``warning: ...``) and progress lines are allowed.

A failure message shows the mutation (the field path and the new value, or the byte edit), the
command, the exit code and stderr: the mutation applied by hand to the shipped file (or to the
record written by :func:`measured_base`) reproduces it. Environment variables:

* ``CI``: derandomized examples (the same every run);
* ``DESIGNCALC_FUZZ_KEEP=DIR``: copy the inputs of each failing run to ``DIR``;
* ``DESIGNCALC_FUZZ_SURVEY=FILE``: append every run (failing or not) as a JSON line to ``FILE``
  and do not fail: a survey of all the distinct failures, where a normal run stops at the first.

``test_fuzz_*_slow`` (marker ``slow``) run five times the examples, the 4-DOF truck case included.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import re
import shutil
import sys
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

import fuzz_harness

if not fuzz_harness.supported():
    pytest.skip("the fuzz harness forks the test process (Linux only)", allow_module_level=True)

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"

CASE_TIMEOUT = 60.0  # [s] per run (a slow CI machine)
DIAGNOSE_TIMEOUT = 120.0  # [s] a diagnosis takes a few seconds

DERANDOMIZE = bool(os.environ.get("CI"))
SURVEY = os.environ.get("DESIGNCALC_FUZZ_SURVEY")
KEEP = os.environ.get("DESIGNCALC_FUZZ_KEEP")

CASE_EXAMPLES = 60
MEASURED_EXAMPLES = 15
SLOW_FACTOR = 5

FUZZ_SETTINGS = dict(deadline=None, derandomize=DERANDOMIZE, print_blob=True,
                     suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                            HealthCheck.filter_too_much])

# shipped cases by model kind (the 4-DOF truck case takes ~5-10 s per run: slow run only)
CASE_GROUPS = {
    "sdof-step": ["krak2016-single", "krak2016-dual"],
    "chain": ["saleh2015-a1-3dof", "saleh2015-a1-3dof-refined", "li2015-truck-sdof"],
    "runup-sdof": ["li2015-fig7-th005", "li2015-fig7-th005-down", "li2015-fig7-th010", "li2015-fig7-th010-down"],
    "rig-sizing": ["krak2016-rig"],
}
SLOW_ONLY = {"chain": ["li2015-truck-4dof"]}
VERBS = {"sdof-step": ["simulate", "simulate", "simulate", "modal"],
         "chain": ["simulate", "simulate", "simulate", "modal"],
         "runup-sdof": ["runup"],
         "rig-sizing": ["size"]}


# --------------------------------------------------------------------------------------------
# writing a (mutated) case document


def _toml_dumps():
    try:
        from designcalc.files.toml import dumps
    except ImportError:
        try:
            from designcalc.diagnosis.casewrite import dumps
        except ImportError:
            dumps = None
    return dumps


@dataclass(frozen=True)
class Raw:
    """A value written as raw TOML text (``inf``, ``nan``, ``1e400``, a 1000-deep nesting...),
    which the case writer cannot produce."""

    text: str
    label: str = ""

    def __repr__(self):
        return self.label or f"<TOML {self.text}>"


def _writable(doc, raws):
    """The document with every Raw (and non-finite float) replaced by a placeholder string."""
    if isinstance(doc, Raw):
        raws.append(doc.text)
        return f"@@fuzz-raw-{len(raws) - 1}@@"
    if isinstance(doc, float) and not math.isfinite(doc):
        raws.append("nan" if math.isnan(doc) else ("inf" if doc > 0 else "-inf"))
        return f"@@fuzz-raw-{len(raws) - 1}@@"
    if isinstance(doc, dict):
        return {k: _writable(v, raws) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_writable(v, raws) for v in doc]
    return doc


def _value_text(v) -> str:
    """Fallback writer of one value (used when the package's writer is not importable)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value_text(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value_text(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _fallback_dumps(doc: dict) -> str:
    """Every top-level table as one inline table (valid TOML, not pretty)."""
    return "".join(f"{json.dumps(k)} = {_value_text(v)}\n" for k, v in doc.items())


def write_case_text(doc: dict) -> str:
    """TOML text of ``doc`` (Raw values written raw); checked to read back as the same document."""
    dumps = _toml_dumps() or _fallback_dumps
    raws: list[str] = []
    text = dumps(_writable(doc, raws))
    for i, raw in enumerate(raws):
        text = text.replace(f'"@@fuzz-raw-{i}@@"', raw)
    return text


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def _resolved(doc):
    """``doc`` with each Raw replaced by what tomllib reads for it (None: unreadable, e.g. too deep)."""
    if isinstance(doc, Raw):
        try:
            return tomllib.loads(f"x = {doc.text}")["x"]
        except (tomllib.TOMLDecodeError, RecursionError):
            return None
    if isinstance(doc, dict):
        return {k: _resolved(v) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_resolved(v) for v in doc]
    return doc


def _has_unreadable(doc) -> bool:
    r = _resolved(doc)

    def walk(x):
        if x is None:
            return True
        if isinstance(x, dict):
            return any(walk(v) for v in x.values())
        if isinstance(x, list):
            return any(walk(v) for v in x)
        return False

    return walk(r)


# --------------------------------------------------------------------------------------------
# the document's leaves


NUMERIC_STR = re.compile(r"^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?P<unit>\s*.*?)\s*$")


def fmt_path(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(document root)"


def walk(obj, path=()):
    yield path, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from walk(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from walk(v, path + (i,))


def numeric_leaves(doc):
    out = []
    for path, v in walk(doc):
        if isinstance(v, bool):
            continue
        if isinstance(v, (int, float)) or (isinstance(v, str) and NUMERIC_STR.match(v)):
            out.append(path)
    return out


def scalar_leaves(doc):
    return [p for p, v in walk(doc) if p and not isinstance(v, (dict, list))]


def dict_paths(doc):
    return [p for p, v in walk(doc) if isinstance(v, dict)]


def key_paths(doc):
    return [p for p, _ in walk(doc) if p and isinstance(p[-1], str)]


def list_paths(doc):
    return [p for p, v in walk(doc) if isinstance(v, list) and v]


def get_at(doc, path):
    for p in path:
        doc = doc[p]
    return doc


def set_at(doc, path, value):
    get_at(doc, path[:-1])[path[-1]] = value


def unit_of(value) -> str:
    if isinstance(value, str):
        m = NUMERIC_STR.match(value)
        if m:
            return m.group("unit").strip()
    return ""


def number_of(value):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str):
        m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)", value)
        if m:
            return float(m.group(1))
    return None


# --------------------------------------------------------------------------------------------
# absurd and mistyped values

NEST = 1000
RAW_INF, RAW_NEG_INF, RAW_NAN = Raw("inf"), Raw("-inf"), Raw("nan")
RAW_OVERFLOW = Raw("1e400")  # tomllib reads it as inf
RAW_NEST_LIST = Raw("[" * NEST + "1" + "]" * NEST, f"<{NEST}-deep nested list [[[...1...]]]>")
RAW_NEST_TABLE = Raw("{a = " * NEST + "1" + "}" * NEST, f"<{NEST}-deep nested inline table {{a = {{a = ...}}}}>")

ABSURD = [0, -1, 1e-18, 1e-300, 1e300, 1e308, -1e300, "inf", "nan", "-inf", RAW_INF, RAW_NAN, RAW_NEG_INF,
          RAW_OVERFLOW, 10 ** 30, 2 ** 63, -(2 ** 63) - 1, True, False, "", "5 N*m/deg", "3 1/min", "2 Hz",
          "1 kg", "7", "abc", "1e999 N*m", "1 m", "-0", [], [1, 2], [["1 deg", "2 N*m"]], {}, {"value": 1},
          RAW_NEST_LIST, RAW_NEST_TABLE]
WITH_UNIT = ["0", "-1", "1e-18", "1e-300", "1e300", "1e308", "-1e300", "inf", "nan", "-inf", "1e30", "1e400", "1e-30"]
SCALES = [-1.0, 1e-9, 1e-3, 1e3, 1e9, 1e15]
UNKNOWN_KEYS = ["fuzz_unknown_key", "J", "type", "Model", "duration"]


def absurd_values(original):
    """Replacement values for a leaf whose original value is ``original``."""
    options = [st.sampled_from(ABSURD)]
    unit = unit_of(original)
    number = number_of(original)
    if unit:
        options.append(st.sampled_from([f"{x} {unit}" for x in WITH_UNIT]))
    if number is not None and number != 0:
        def scaled(f, unit=unit, number=number):
            v = number * f
            return f"{v!r} {unit}" if unit else v

        options.append(st.sampled_from(SCALES).map(scaled))
    return st.one_of(*options)


# --------------------------------------------------------------------------------------------
# mutations of a case file


class CaseMutation:
    """A mutated shipped case: ``data`` are the bytes to run (shown by its description)."""

    def __init__(self, case: str, verb: str, description: str, data: bytes):
        self.case = case  # shipped case name (cases/<case>.toml)
        self.verb = verb
        self.description = description
        self.data = data

    def __repr__(self):
        return f"CaseMutation(cases/{self.case}.toml: {self.description}; verb: {self.verb})"


def shipped(case: str) -> bytes:
    return (CASES / f"{case}.toml").read_bytes()


def _doc_mutation(draw, doc):
    """One mutation of the parsed document: (description, new document)."""
    doc = copy.deepcopy(doc)
    kinds = ["numeric", "numeric", "numeric", "numeric", "any-leaf", "delete-key", "unknown-key"]
    if list_paths(doc):  # (a run-up case has no list)
        kinds.append("duplicate-entry")
    kind = draw(st.sampled_from(kinds))
    if kind == "numeric" or kind == "any-leaf":
        leaves = numeric_leaves(doc) if kind == "numeric" else scalar_leaves(doc)
        path = draw(st.sampled_from(leaves))
        old = get_at(doc, path)
        new = draw(absurd_values(old) if kind == "numeric" else st.one_of(
            absurd_values(old), st.sampled_from(["", "none", "UNKNOWN", "Ramp", "sdof", "III", "up ", "é"])))
        set_at(doc, path, new)
        return f"set {fmt_path(path)} = {new!r} (was {old!r})", doc
    if kind == "delete-key":
        path = draw(st.sampled_from(key_paths(doc)))
        del get_at(doc, path[:-1])[path[-1]]
        return f"delete key {fmt_path(path)}", doc
    if kind == "unknown-key":
        path = draw(st.sampled_from(dict_paths(doc)))
        table = get_at(doc, path)
        key = draw(st.sampled_from([k for k in UNKNOWN_KEYS if k not in table]))
        value = draw(st.sampled_from([1, "1 s", "x", True, {}, {"a": 1}]))
        table[key] = value
        return f"add key {fmt_path(path + (key,))} = {value!r}", doc
    # duplicate an entry of a list: a [[couplings]] table, a breakpoint, a speed-table row...
    path = draw(st.sampled_from(list_paths(doc)))
    lst = get_at(doc, path)
    i = draw(st.integers(0, len(lst) - 1))
    lst.insert(i + 1, copy.deepcopy(lst[i]))
    return f"duplicate {fmt_path(path + (i,))} (inserted again at [{i + 1}])", doc


def _text_mutation(draw, data: bytes):
    """One byte-level mutation of the shipped file: (description, new bytes)."""
    kind = draw(st.sampled_from(["truncate", "insert-byte", "replace-byte", "delete-byte", "bom",
                                 "nest-top", "duplicate-line", "duplicate-header"]))
    n = len(data)
    if kind == "truncate":
        k = draw(st.integers(0, n - 1))
        return f"truncate after byte {k} (of {n})", data[:k]
    if kind == "insert-byte":
        k = draw(st.integers(0, n))
        b = draw(st.integers(0, 255))
        return f"insert byte 0x{b:02x} at offset {k}", data[:k] + bytes([b]) + data[k:]
    if kind == "replace-byte":
        k = draw(st.integers(0, n - 1))
        b = draw(st.integers(0, 255))
        return f"replace byte {k} (0x{data[k]:02x}) by 0x{b:02x}", data[:k] + bytes([b]) + data[k + 1:]
    if kind == "delete-byte":
        k = draw(st.integers(0, n - 1))
        return f"delete byte {k} (0x{data[k]:02x})", data[:k] + data[k + 1:]
    if kind == "bom":
        return "prepend a UTF-8 byte-order mark (EF BB BF)", b"\xef\xbb\xbf" + data
    if kind == "nest-top":
        raw = draw(st.sampled_from([RAW_NEST_LIST, RAW_NEST_TABLE]))
        return f"prepend the line 'x = {raw!r}'", f"x = {raw.text}\n".encode() + data
    lines = data.decode("utf-8").splitlines(keepends=True)
    if kind == "duplicate-line":
        idx = [i for i, line in enumerate(lines) if re.match(r"^\s*[A-Za-z_][\w-]*\s*=", line)]
        i = draw(st.sampled_from(idx))
        return (f"duplicate line {i + 1} ({lines[i].strip()[:60]!r})",
                "".join(lines[: i + 1] + [lines[i]] + lines[i + 1:]).encode())
    idx = [i for i, line in enumerate(lines) if re.match(r"^\s*\[[^\[]", line)]
    i = draw(st.sampled_from(idx))
    return (f"append a second header {lines[i].strip()!r} with 'fuzz = 1' at the end",
            data + f"\n{lines[i].strip()}\nfuzz = 1\n".encode())


@st.composite
def case_mutations(draw, groups):
    model = draw(st.sampled_from(sorted(groups)))
    case = draw(st.sampled_from(groups[model]))
    verb = draw(st.sampled_from(VERBS[model]))
    data = shipped(case)
    if draw(st.integers(0, 3)) < 3:  # three in four: a mutation of the parsed document
        doc = tomllib.loads(data.decode("utf-8"))
        description, new = _doc_mutation(draw, doc)
        text = write_case_text(new)
        if not _has_unreadable(new):  # the harness's own check of the writer
            back = tomllib.loads(text)
            assert _same(back, _resolved(new)), f"fuzz harness: the TOML writer changed the document ({description})"
        return CaseMutation(case, verb, description + " (document rewritten by the case writer)", text.encode())
    description, new = _text_mutation(draw, data)
    return CaseMutation(case, verb, description, new)


# --------------------------------------------------------------------------------------------
# running and checking


def _snapshot(directory: Path) -> dict:
    return {str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob("*")) if p.is_file()}


class FuzzDir:
    """A fresh temporary directory per run (``in/`` inputs, ``out`` the --out, ``tmp`` TMPDIR),
    removed afterwards."""

    def __enter__(self):
        self.root = Path(tempfile.mkdtemp(prefix="designcalc-fuzz-"))
        (self.root / "in").mkdir()
        (self.root / "tmp").mkdir()
        return self

    def __exit__(self, *exc):
        shutil.rmtree(self.root, ignore_errors=True)
        return False


def _problems(run, timeout: float, before: dict, after: dict) -> list[str]:
    code, err, seconds, timed_out = run
    found = []
    if timed_out:
        found.append(f"time bound: no result within {timeout:.0f} s (twice)")
    elif code < 0:
        import signal as _signal

        found.append(f"crash: killed by signal {_signal.Signals(-code).name}")
    elif code not in (0, 2):
        found.append(f"exit code {code} (only 0 and 2 are allowed)")
    for needle in ("internal error", "Traceback", "out of memory", "MemoryError"):
        if needle in err:
            found.append(f"stderr contains {needle!r}")
    if code == 2:
        lines = [line for line in err.splitlines() if line.strip()]
        if len(lines) != 1:
            found.append(f"exit 2 with {len(lines)} non-empty stderr lines (exactly one is allowed)")
        elif not lines[0].startswith("designcalc: error: "):
            found.append("exit 2 but the stderr line does not start with 'designcalc: error: '")
    if before != after:
        changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
        found.append(f"input directory changed (written, created or removed: {changed})")
    return found


def _keep(fd: FuzzDir, label: str) -> str:
    if not KEEP:
        return ""
    dest = Path(KEEP) / f"{label}-{hashlib.sha256(str(sorted(_snapshot(fd.root / 'in').items())).encode()).hexdigest()[:10]}"
    shutil.copytree(fd.root / "in", dest, dirs_exist_ok=True)
    return f"\n  inputs kept in: {dest}"


def check_run(fd: FuzzDir, argv, timeout: float, mutation: str, label: str) -> None:
    """Run ``designcalc argv`` in a forked child and assert the contract (see the module docstring)."""
    __tracebackhide__ = True
    before = _snapshot(fd.root / "in")
    out_dir = fd.root / "out"
    run = fuzz_harness.run_cli([*argv, "--out", out_dir], timeout=timeout, cwd=fd.root, tmpdir=fd.root / "tmp")
    first_seconds = run.seconds
    if run.killed_by_timeout:  # once more: a busy machine may stall a run
        shutil.rmtree(out_dir, ignore_errors=True)
        run = fuzz_harness.run_cli([*argv, "--out", out_dir], timeout=timeout, cwd=fd.root, tmpdir=fd.root / "tmp")
    after = _snapshot(fd.root / "in")
    problems = _problems(run, timeout, before, after)
    shown = " ".join(str(a).replace(str(fd.root), "$FUZZ") for a in run.argv)
    if SURVEY:
        with open(SURVEY, "a") as fh:
            fh.write(json.dumps({"label": label, "mutation": mutation, "command": f"designcalc {shown}",
                                 "exit_code": run.exit_code, "stderr": run.stderr[:4000],
                                 "seconds": round(run.seconds, 3), "first_seconds": round(first_seconds, 3),
                                 "killed_by_timeout": run.killed_by_timeout, "max_rss_kib": run.max_rss_kib,
                                 "problems": problems}) + "\n")
        return
    if problems:
        stderr = "\n".join("    " + line for line in run.stderr.rstrip("\n").splitlines()[:40]) or "    (empty)"
        raise AssertionError(
            "designcalc fuzz failure: " + "; ".join(problems)
            + f"\n  mutation: {mutation}"
            + f"\n  command: designcalc {shown}   ($FUZZ = a fresh temporary directory; inputs in $FUZZ/in)"
            + f"\n  exit code: {run.exit_code}; {run.seconds:.2f} s"
            + (f" (first attempt {first_seconds:.2f} s, also at the bound)" if run.killed_by_timeout else "")
            + f"; killed by the time bound: {run.killed_by_timeout}"
            + "\n  stderr:\n" + stderr + _keep(fd, label))


# --------------------------------------------------------------------------------------------
# case files


@pytest.fixture(scope="module")
def warm_cases():
    """Compile every kernel the case verbs use before the first fork."""
    work = Path(tempfile.mkdtemp(prefix="designcalc-fuzz-warm-"))
    try:
        fuzz_harness.warm_up([
            ["simulate", CASES / "krak2016-single.toml"],
            ["modal", CASES / "krak2016-single.toml"],
            ["simulate", CASES / "saleh2015-a1-3dof-refined.toml"],
            ["simulate", CASES / "li2015-truck-sdof.toml"],
            ["modal", CASES / "saleh2015-a1-3dof.toml"],
            ["runup", CASES / "li2015-fig7-th005.toml"],
            ["runup", CASES / "li2015-fig7-th010-down.toml"],
            ["size", CASES / "krak2016-rig.toml"],
        ], work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _check_case(m: CaseMutation) -> None:
    with FuzzDir() as fd:
        path = fd.root / "in" / f"{m.case}.toml"
        path.write_bytes(m.data)
        check_run(fd, [m.verb, path], CASE_TIMEOUT, repr(m), m.case)


@settings(max_examples=CASE_EXAMPLES, **FUZZ_SETTINGS)
@given(m=case_mutations(CASE_GROUPS))
def test_fuzz_case_files(warm_cases, m):
    _check_case(m)


@pytest.mark.slow
@settings(max_examples=SLOW_FACTOR * CASE_EXAMPLES, **FUZZ_SETTINGS)
@given(m=case_mutations({k: v + SLOW_ONLY.get(k, []) for k, v in CASE_GROUPS.items()}))
def test_fuzz_case_files_slow(warm_cases, m):
    _check_case(m)


# --------------------------------------------------------------------------------------------
# measured files

MEASURED_CASE = CASES / "krak2016-single.toml"
COLUMNS = ("t", "omega", "torque")


@pytest.fixture(scope="module")
def measured_base():
    """The measured record: krak2016-single simulated in this process (which also compiles the
    step-response kernels), columns t, omega and torque (= the excitation) with seeded noise on
    omega (0.01 rad/s) and torque (0.5 N*m); one diagnosis of it warms the diagnosis up."""
    import numpy as np

    import designcalc

    frame = designcalc.run(designcalc.load_case(MEASURED_CASE)).to_dataframe()
    rng = np.random.default_rng(2016)
    cols = {"t": frame["t"].to_numpy(dtype=float),
            "omega": frame["omega"].to_numpy(dtype=float) + rng.normal(0.0, 0.01, len(frame)),
            "torque": frame["excitation"].to_numpy(dtype=float) + rng.normal(0.0, 0.5, len(frame))}
    work = Path(tempfile.mkdtemp(prefix="designcalc-fuzz-warm-"))
    try:
        csv = work / "measured.csv"
        csv.write_bytes(render_csv(list(COLUMNS), [[repr(float(v)) for v in row] for row in zip(*cols.values())]))
        fuzz_harness.warm_up([["diagnose", MEASURED_CASE, "--measured", csv]], work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return cols


def render_csv(header, rows, sep=",", newline="\n") -> bytes:
    return (sep.join(header) + newline + "".join(sep.join(r) + newline for r in rows)).encode("utf-8")


@dataclass(frozen=True)
class MeasuredMutation:
    kind: str
    params: tuple  # (name, value) pairs

    @property
    def p(self) -> dict:
        return dict(self.params)

    @property
    def description(self) -> str:
        p = self.p
        k = self.kind
        if k == "drop-column":
            return f"drop column {p['col']!r}"
        if k == "rename-column":
            return f"rename column {p['col']!r} to {p['new']!r}"
        if k == "nan-run":
            return f"column {p['col']!r}: rows {p['start']}..{p['start'] + p['length'] - 1} set to {p['token']!r}"
        if k == "constant":
            return f"column {p['col']!r}: every value set to {p['value']!r}"
        if k == "duplicate-timestamps":
            return {"each-twice": "every row written twice (each time stamp repeated)",
                    "block": f"rows {p['start']}..{p['start'] + 49} all get the time stamp of row {p['start']}",
                    "all": "every time stamp set to 0"}[p["mode"]]
        if k == "reverse-time":
            return {"rows": "rows in reverse order", "negate": "t negated (time runs backwards)",
                    "shuffle": "rows shuffled (numpy default_rng(0).permutation)"}[p["mode"]]
        if k == "huge":
            return f"column {p['col']!r}: {p['how']}"
        if k == "scale-time":
            return f"t multiplied by {p['factor']!r}"
        if k == "rows":
            return f"keep {p['how']}"
        if k == "filename":
            return f"file name {p['name']!r} (content unchanged)"
        if k == "empty":
            return "empty file (0 bytes)"
        if k == "header-only":
            return "only the header line 't,omega,torque'"
        if k == "non-utf8":
            return {"header": "byte 0xff inserted in the header (after 'omeg')",
                    "cell": f"byte 0xe9 (latin-1 e-acute) appended to data row {p['row']} (its torque cell)",
                    "utf16": "whole file encoded as UTF-16 (with BOM)"}[p["where"]]
        if k == "truncate":
            return f"truncate after byte {p['at']} of the file"
        if k == "insert-byte":
            return f"insert byte 0x{p['byte']:02x} at offset {p['at']} of the file"
        if k == "separator":
            return f"separator {p['sep']!r} instead of ','"
        if k == "bom":
            return "prepend a UTF-8 byte-order mark"
        if k == "crlf":
            return "CRLF line ends"
        if k == "jitter":
            return f"time stamps jittered by up to {p['fraction']!r} of a step (numpy default_rng(1))"
        if k == "gap":
            return f"rows {p['start']}..{p['start'] + p['length'] - 1} removed (a gap in the time base)"
        if k == "extra-column":
            return f"extra column {p['name']!r}: {p['what']}"
        return f"{k} {p}"

    def __repr__(self):
        return f"MeasuredMutation({self.description}; base record of krak2016-single, columns t,omega,torque)"

    def build(self, base) -> tuple[str, bytes]:
        """(file name, bytes) of the mutated record."""
        import numpy as np

        p = self.p
        k = self.kind
        name = "measured.csv"
        cols = {c: np.array(v, dtype=float) for c, v in base.items()}
        n = len(cols["t"])
        columns = [[c, [repr(float(x)) for x in cols[c]]] for c in COLUMNS]  # [header name, cells]
        cells = {c: cl for c, cl in columns}
        sep, newline = ",", "\n"

        def header():
            return [c for c, _ in columns]

        def rows():
            return [list(r) for r in zip(*(cl for _, cl in columns))]

        def csv(rows_=None):
            return render_csv(header(), rows() if rows_ is None else rows_, sep=sep, newline=newline)

        if k == "drop-column":
            columns = [c for c in columns if c[0] != p["col"]]
        elif k == "rename-column":
            for c in columns:
                if c[0] == p["col"]:
                    c[0] = p["new"]
        elif k == "nan-run":
            start = min(p["start"], n - 1)
            for i in range(start, min(n, start + p["length"])):
                cells[p["col"]][i] = p["token"]
        elif k == "constant":
            cells[p["col"]][:] = [repr(p["value"])] * n
        elif k == "duplicate-timestamps":
            if p["mode"] == "each-twice":
                return name, csv([r for r in rows() for _ in (0, 1)])
            if p["mode"] == "block":
                s = min(p["start"], n - 50)
                for i in range(s, s + 50):
                    cells["t"][i] = cells["t"][s]
            else:
                cells["t"][:] = ["0.0"] * n
        elif k == "reverse-time":
            if p["mode"] == "rows":
                return name, csv(rows()[::-1])
            if p["mode"] == "negate":
                cells["t"][:] = [repr(-x) for x in cols["t"]]
            else:
                perm = np.random.default_rng(0).permutation(n)
                r = rows()
                return name, csv([r[i] for i in perm])
        elif k == "huge":
            how = p["how"]
            if how.startswith("times "):
                f = float(how.split()[1])
                cells[p["col"]][:] = [repr(float(x) * f) for x in cols[p["col"]]]
            else:  # "row R set to V"
                _, r, _, _, v = how.split()
                cells[p["col"]][int(r)] = v
        elif k == "scale-time":
            cells["t"][:] = [repr(x * p["factor"]) for x in cols["t"]]
        elif k == "rows":
            how = p["how"]
            r = rows()
            if how.startswith("the first"):
                r = r[: int(how.split()[2])]
            else:  # "every Nth row"
                r = r[:: int(how.split()[1][:-2])]
            return name, csv(r)
        elif k == "filename":
            name = p["name"]
        elif k == "empty":
            return name, b""
        elif k == "header-only":
            return name, csv([])
        elif k == "non-utf8":
            data = csv()
            if p["where"] == "header":
                return name, data.replace(b"omeg", b"omeg\xff", 1)
            if p["where"] == "cell":
                lines = data.split(b"\n")
                lines[p["row"] + 1] += b"\xe9"
                return name, b"\n".join(lines)
            return name, data.decode().encode("utf-16")
        elif k in ("truncate", "insert-byte"):
            data = csv()
            at = min(p["at"], len(data))
            if k == "truncate":
                return name, data[:at]
            return name, data[:at] + bytes([p["byte"]]) + data[at:]
        elif k == "separator":
            sep = p["sep"]
        elif k == "bom":
            return name, b"\xef\xbb\xbf" + csv()
        elif k == "crlf":
            newline = "\r\n"
        elif k == "jitter":
            step = float(np.median(np.diff(cols["t"])))
            jit = np.random.default_rng(1).uniform(-p["fraction"], p["fraction"], n) * step
            cells["t"][:] = [repr(x) for x in cols["t"] + jit]
        elif k == "gap":
            r = rows()
            s = min(p["start"], n - p["length"])
            return name, csv(r[:s] + r[s + p["length"]:])
        elif k == "extra-column":
            omega, t = cols["omega"], cols["t"]
            theta = 0.2007 + np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
            values = {"theta-rad": theta, "theta-deg": theta * 180 / math.pi, "alpha-zero": np.zeros(n),
                      "text": None, "u_dot": omega * 0.5}[p["what"]]
            columns.append([p["name"], ["x"] * n if values is None else [repr(float(x)) for x in values]])
        return name, csv()


@st.composite
def measured_mutations(draw):
    k = draw(st.sampled_from(["drop-column", "rename-column", "nan-run", "constant", "duplicate-timestamps",
                              "reverse-time", "huge", "scale-time", "rows", "filename", "empty", "header-only",
                              "non-utf8", "truncate", "insert-byte", "separator", "bom", "crlf", "jitter", "gap",
                              "extra-column"]))
    col = st.sampled_from(list(COLUMNS))
    p: dict = {}
    if k == "drop-column":
        p = {"col": draw(col)}
    elif k == "rename-column":
        p = {"col": draw(col), "new": draw(st.sampled_from(["Omega", " omega ", "w", "time", "T", "theta", "alpha",
                                                            "u_dot", "torque", "omega", "t", "", "ω"]))}
    elif k == "nan-run":
        p = {"col": draw(col), "start": draw(st.sampled_from([0, 1, 1000, 1600, 3198])),
             "length": draw(st.sampled_from([1, 3, 4, 40, 4000])),
             "token": draw(st.sampled_from(["", "nan", "NaN", "abc", "inf", "-inf"]))}
    elif k == "constant":
        p = {"col": draw(col), "value": draw(st.sampled_from([0.0, 1.0, 1e300, -1.0]))}
    elif k == "duplicate-timestamps":
        p = {"mode": draw(st.sampled_from(["each-twice", "block", "all"])), "start": draw(st.sampled_from([0, 500, 3000]))}
    elif k == "reverse-time":
        p = {"mode": draw(st.sampled_from(["rows", "negate", "shuffle"]))}
    elif k == "huge":
        p = {"col": draw(col), "how": draw(st.sampled_from(
            ["times 1e300", "times -1e300", "times 1e308", "times 1e-300", "row 100 set to 1e308",
             "row 100 set to 1e400", "row 100 set to -inf", "row 100 set to 1e-320"]))}
    elif k == "scale-time":
        p = {"factor": draw(st.sampled_from([1e-9, 1e-3, 1e3, 1e6, 1e300]))}
    elif k == "rows":
        p = {"how": draw(st.sampled_from(["the first 0 rows", "the first 1 rows", "the first 63 rows",
                                          "the first 64 rows", "the first 200 rows", "every 10th row",
                                          "every 100th row"]))}
    elif k == "filename":
        p = {"name": draw(st.sampled_from(["run_$1_$2.csv", "run $HOME.csv", "run_%s_{0}_%(x)s.csv", "rün ω.csv",
                                           "run'\";.csv", "run\\1.csv", "run", "run.txt", "run.CSV",
                                           "run.toml", "a b.csv"]))}
    elif k == "non-utf8":
        p = {"where": draw(st.sampled_from(["header", "cell", "utf16"])), "row": draw(st.sampled_from([0, 10, 2000]))}
    elif k == "truncate":
        p = {"at": draw(st.integers(0, 130000))}
    elif k == "insert-byte":
        p = {"at": draw(st.integers(0, 130000)), "byte": draw(st.integers(0, 255))}
    elif k == "separator":
        p = {"sep": draw(st.sampled_from([";", "\t", " ", ", "]))}
    elif k == "jitter":
        p = {"fraction": draw(st.sampled_from([0.005, 0.02, 0.3, 0.49]))}
    elif k == "gap":
        p = {"start": draw(st.sampled_from([10, 1000, 3000])), "length": draw(st.sampled_from([2, 4, 6, 1000]))}
    elif k == "extra-column":
        p = {"name": draw(st.sampled_from(["theta", "alpha", "u_dot", "note"])),
             "what": draw(st.sampled_from(["theta-rad", "theta-deg", "alpha-zero", "text", "u_dot"]))}
    return MeasuredMutation(k, tuple(sorted(p.items())))


def _check_measured(base, m: MeasuredMutation) -> None:
    name, data = m.build(base)
    with FuzzDir() as fd:
        case = fd.root / "in" / MEASURED_CASE.name
        case.write_bytes(MEASURED_CASE.read_bytes())
        csv = fd.root / "in" / name
        csv.write_bytes(data)
        check_run(fd, ["diagnose", case, "--measured", csv], DIAGNOSE_TIMEOUT, repr(m), "measured")


@settings(max_examples=MEASURED_EXAMPLES, **FUZZ_SETTINGS)
@given(m=measured_mutations())
def test_fuzz_measured_files(measured_base, m):
    _check_measured(measured_base, m)


@pytest.mark.slow
@settings(max_examples=SLOW_FACTOR * MEASURED_EXAMPLES, **FUZZ_SETTINGS)
@given(m=measured_mutations())
def test_fuzz_measured_files_slow(measured_base, m):
    _check_measured(measured_base, m)


def test_fuzz_harness_bounds(tmp_path):
    """The harness itself: the exit code, stderr, the time bound and the memory bound."""
    import designcalc.cli as cli

    real = cli.main

    def hang(argv):
        import time

        while True:
            time.sleep(0.01)

    def allocate(argv):
        import numpy as np

        try:
            np.ones(int(3 * fuzz_harness.GIB) // 8)
        except MemoryError:
            sys.stderr.write("bounded\n")
            return 2
        return 0

    def noisy(argv):
        sys.stderr.write("x" * 300_000 + "\nlast\n")  # more than a pipe holds
        return 3

    try:
        cli.main = hang
        code, err, seconds, timed_out = fuzz_harness.run_cli(["x"], timeout=1, kill_margin=1)
        assert timed_out and code < 0 and seconds < 5
        cli.main = allocate
        assert tuple(fuzz_harness.run_cli(["x"], timeout=20))[:2] == (2, "bounded\n")
        cli.main = noisy
        code, err, _, timed_out = fuzz_harness.run_cli(["x"], timeout=20)
        assert (code, timed_out) == (3, False) and err.endswith("\nlast\n")
    finally:
        cli.main = real
    code, err, _, _ = fuzz_harness.run_cli(["simulate", tmp_path / "no-such-case.toml", "--out", tmp_path / "o"])
    assert code == 2 and err.startswith("designcalc: error: ") and len(err.splitlines()) == 1
