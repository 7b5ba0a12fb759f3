"""Uncertainty studies (designcalc uncertainty): validation against closed forms (the natural period
of a linear rig with a normal inertia; the Sobol' indices of the Ishigami function), identical
rows on every executor, determinism with the seed, resume, and one-line refusals of bad input."""

from __future__ import annotations

import io
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("SALib", reason="SALib computes the Sobol' indices (a core dependency)")
pytest.importorskip("pyarrow", reason="pyarrow writes samples.parquet (a core dependency)")

from designcalc.cli import main  # noqa: E402
from designcalc.errors import InputError  # noqa: E402
from designcalc.files.cases import load_case  # noqa: E402
from designcalc.uncertainty import load_samples, parse_limit, parse_tolerance, run_uncertainty  # noqa: E402
from designcalc.uncertainty.design import unit_design  # noqa: E402
from designcalc.uncertainty.distributions import check_tolerances  # noqa: E402
from designcalc.uncertainty.summary import UNITS, metric_sensitivity  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "fixtures" / "rig-single.toml"

#: a linear single-stage rig: one stiffness K = 100 N*m/deg over +-20 deg, no clearance, no
#: hysteresis; tau_n = 2 pi sqrt(J/K) = 0.1439 s at J = 3 kg*m^2
LINEAR = """
[case]
id = "linear-single-stage"
title = "Linear single-stage rig (validation)"
model = "sdof-step"
source = "designcalc validation case"

[inertia]
J = "3 kg*m^2"

[damping]
zeta = 0.02

[damper]
elastic = [["-20 deg", "-2000 N*m"], ["20 deg", "2000 N*m"]]

[excitation]
type = "ramp"
initial_torque = "500 N*m"
final_torque = "0 N*m"
ramp_time = "4 ms"

[simulation]
duration = "0.3 s"
sample_period = "1 ms"
"""


@pytest.fixture(scope="module")
def linear_case(tmp_path_factory):
    path = tmp_path_factory.mktemp("linear") / "linear.toml"
    path.write_text(LINEAR, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def short_case(tmp_path_factory):
    """The sweep tests' fixture rig with a 0.4 s record (a sample takes ~0.1 s)."""
    text = FIXTURE.read_text(encoding="utf-8").replace('duration = "1.5 s"', 'duration = "0.4 s"')
    path = tmp_path_factory.mktemp("case") / "short.toml"
    path.write_text(text, encoding="utf-8")
    return path


TOLS = ["inertia.J=normal:2.92 kg*m^2:0.15", "damper.hysteresis_scale=uniform:0.7:1.3"]


def _study(case_path, out, tols=TOLS, samples=8, **kw):
    case = load_case(case_path)
    kw.setdefault("progress", False)
    kw.setdefault("stream", io.StringIO())
    return run_uncertainty(case, [parse_tolerance(t) for t in tols], out, samples, **kw)


@pytest.fixture(scope="module")
def serial(short_case, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return out, _study(short_case, out, seed=7, jobs=1, limits=[parse_limit("t_ds_ss>1.5")])


# ------------------------------------------------------------------------------ validation
def test_natural_period_of_a_normal_inertia_matches_the_first_order_propagation(linear_case, tmp_path):
    """J ~ N(mu, sigma^2), tau = 2 pi sqrt(J/K): first order E[tau] = tau(mu), sigma_tau/tau = sigma_J/(2 mu).

    Tolerances, derived (s = sigma_J/mu = 0.05, N = 2000):
    * the first-order formula's own error: with J = mu (1 + e), sqrt(1 + e) = 1 + e/2 - e^2/8 + e^3/16,
      E[tau]/tau(mu) = 1 - s^2/8 (3.1e-4) and sigma_tau/(tau(mu) s/2) = 1 + 7 s^2/16 (1.1e-3);
    * the sampling error: the variance of a Latin-hypercube mean of any square-integrable function is
      at most sigma^2/(N - 1), that of N - 1 independent draws (Owen 1997); the sample mean and the
      sample variance are such means (of tau and of (tau - E tau)^2), so the iid standard errors with
      N - 1 bound them: SE(mean)/tau = (s/2)/sqrt(N - 1) = 5.6e-4, SE(sd)/sd = 1/sqrt(2 (N - 1)) = 0.0158
      (tau normal to first order);
    * 4 standard errors of margin (a failure by chance below 1e-4).
    The truncation at 8 SD removes 1.2e-15 of the mass (no validity bound within 20 SD: J > 0).
    """
    mu, s, n = 3.0, 0.05, 2000
    summary = _study(linear_case, tmp_path, tols=[f"inertia.J=normal:{mu}:{s * mu}"], samples=n, seed=3, jobs=1)
    assert summary.n_failed == 0
    doc = json.loads((tmp_path / "summary.json").read_text())
    k = 100.0 * 180.0 / math.pi  # 100 N*m/deg in N*m/rad
    tau0 = 2.0 * math.pi * math.sqrt(mu / k)
    stats = doc["metrics"]["natural_period"]
    assert stats["nominal"] == pytest.approx(tau0, rel=1e-12)
    assert stats["n_valid"] == n
    mean_tol = s**2 / 8 + 4 * (s / 2) / math.sqrt(n - 1)
    std_tol = 7 * s**2 / 16 + 4 / math.sqrt(2 * (n - 1))
    assert abs(stats["mean"] / tau0 - 1) < mean_tol
    assert abs(stats["std"] / (tau0 * s / 2) - 1) < std_tol
    # the drawn inertias themselves: mean and SD of the normal
    df = load_samples(tmp_path)
    j = df["inertia.J [kg*m^2]"].to_numpy()
    assert abs(j.mean() / mu - 1) < 4 * s / math.sqrt(n - 1)
    assert abs(j.std(ddof=1) / (s * mu) - 1) < 4 / math.sqrt(2 * (n - 1))
    # tau is monotone in J alone: the rank correlation is exactly 1
    assert doc["sensitivity"]["method"] == "spearman"
    assert doc["sensitivity"]["indices"]["natural_period"]["inertia.J"]["rho"] == pytest.approx(1.0, abs=1e-12)


def _ishigami(x: np.ndarray, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    """f(x) = sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3 (Ishigami & Homma 1990)."""
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def _ishigami_indices(a: float = 7.0, b: float = 0.1) -> tuple[list[float], list[float]]:
    """Analytic S1 and ST of the Ishigami function (Homma & Saltelli 1996; Sobol' & Levitan 1999):
    V1 = (1 + b pi^4/5)^2 / 2, V2 = a^2/8, V3 = 0, V13 = b^2 pi^8 (1/18 - 1/50),
    V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2."""
    pi = math.pi
    v1, v2, v13 = 0.5 * (1 + b * pi**4 / 5) ** 2, a**2 / 8, b**2 * pi**8 * (1 / 18 - 1 / 50)
    v = a**2 / 8 + b * pi**4 / 5 + b**2 * pi**8 / 18 + 0.5
    return [v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v]


def test_sobol_indices_of_the_ishigami_function_match_the_published_values():
    """The study's sensitivity path (Saltelli design, inverse CDF of uniform:-pi:pi, SALib estimators)
    on Ishigami's function: S1 = 0.314, 0.442, 0.0 and ST1 = 0.558 (the published values; the
    analytic ones to 4 digits) inside the 95 % intervals the code reports, which are themselves
    narrower than 0.05 (N = 4096 base samples; the intervals shrink as N^-1/2)."""
    s1, st = _ishigami_indices()
    assert [round(v, 3) for v in s1] == [0.314, 0.442, 0.0] and round(st[0], 3) == 0.558
    from designcalc.uncertainty.distributions import Tolerance

    names = ["x1", "x2", "x3"]
    tols = [Tolerance(n, "uniform", (-math.pi, math.pi), f"{n}=uniform:-pi:pi",
                      params={"low": -math.pi, "high": math.pi}) for n in names]
    u = unit_design(4096, 3, sensitivity="sobol", seed=11)
    x = np.column_stack([t.ppf(u[:, j]) for j, t in enumerate(tols)])
    assert x.min() >= -math.pi and x.max() <= math.pi
    y = _ishigami(x)
    indices, why = metric_sensitivity(True, x, y, np.ones(y.size, bool), names, seed=11)
    assert why is None
    for j, name in enumerate(names):
        got = indices[name]
        assert got["S1_conf"] < 0.05 and got["ST_conf"] < 0.05
        assert abs(got["S1"] - s1[j]) <= got["S1_conf"], (name, got, s1[j])
        assert abs(got["ST"] - st[j]) <= got["ST_conf"], (name, got, st[j])
    # a Sobol' index is a share of variance: a wrong estimator (e.g. x2 and x3 swapped) is caught
    assert abs(indices["x3"]["S1"] - s1[1]) > 10 * indices["x3"]["S1_conf"]


def test_rank_correlations_on_a_plain_design_say_so():
    rng = np.random.default_rng(0)
    x = rng.uniform(size=(200, 2))
    y = 3 * x[:, 0] + 0.01 * rng.normal(size=200)
    ind, why = metric_sensitivity(False, x, y, np.ones(200, bool), ["a", "b"])
    assert why is None and ind["a"]["rho"] > 0.99 and ind["a"]["rho_low"] < ind["a"]["rho"] < ind["a"]["rho_high"]
    assert abs(ind["b"]["rho"]) < 0.2
    ind, why = metric_sensitivity(True, np.vstack([x, x[:56]]), np.r_[y, [np.nan] * 56], np.ones(256, bool), ["a", "b"])
    assert ind is None and "every run" in why


# ------------------------------------------------------------------------------ files, executors
def _validate_summary(doc: dict) -> None:
    """summary.json against its JSON Schema (docs/schemas/uncertainty-summary.schema.json)."""
    jsonschema = pytest.importorskip("jsonschema", reason="jsonschema is in the dev extra")
    schema = json.loads((Path(__file__).resolve().parents[1] / "docs" / "schemas"
                         / "uncertainty-summary.schema.json").read_text(encoding="utf-8"))
    jsonschema.validate(doc, schema)


def test_samples_summary_and_units(serial):
    out, summary = serial
    assert (summary.n_rows, summary.n_failed) == (8, 0)
    csv = pd.read_csv(out / "samples.csv")
    assert list(csv.columns[:5]) == ["sample", "inertia.J [kg*m^2]", "damper.hysteresis_scale [-]", "status", "error"]
    assert "natural_period [s]" in csv.columns and "t_ds_ss [t/tau_n]" in csv.columns
    pq = load_samples(out)
    assert list(pq.columns) == list(csv.columns)
    assert list(pq["sample"]) == list(range(8))
    np.testing.assert_array_equal(pq["natural_period [s]"].to_numpy(), csv["natural_period [s]"].to_numpy())
    # LHS: one sample in each eighth of the uniform's range
    h = pq["damper.hysteresis_scale [-]"].to_numpy()
    assert sorted(np.floor((h - 0.7) / 0.6 * 8).astype(int)) == list(range(8))
    doc = json.loads((out / "summary.json").read_text())
    _validate_summary(doc)
    tp = doc["metrics"]["natural_period"]
    v = pq["natural_period [s]"].to_numpy()
    assert tp["mean"] == pytest.approx(v.mean(), rel=1e-12) and tp["std"] == pytest.approx(v.std(ddof=1), rel=1e-12)
    assert tp["q50"] == pytest.approx(np.median(v), rel=1e-12)
    lim = doc["limits"][0]
    t = pq["t_ds_ss [t/tau_n]"].to_numpy(dtype=float)
    assert lim["probability"] == pytest.approx(np.sum(t[np.isfinite(t)] > 1.5) / 8)
    assert lim["p_null"] == pytest.approx(np.sum(~np.isfinite(t)) / 8)
    # every numeric leaf has a unit, and every unit names a numeric leaf
    units = doc["units"]
    assert units["metrics.natural_period.mean"] == "s" and units["tolerances[0].nominal"] == "kg*m^2"
    assert units["metrics.p2p_torque_p1.q95"] == "N*m" and units["limits[0].value"] == "t/tau_n"
    leaves = []

    def walk(o, p):
        if isinstance(o, dict):
            for k, x in o.items():
                if p == () and k == "units":
                    continue
                walk(x, p + (k,))
        elif isinstance(o, list):
            for i, x in enumerate(o):
                walk(x, p + (i,))
        elif isinstance(o, (int, float)) and not isinstance(o, bool):
            leaves.append(p)

    walk(doc, ())
    from designcalc.uncertainty.summary import jq_path

    missing = [jq_path(p) for p in leaves if jq_path(p) not in units]
    assert not missing, missing
    assert all(u for u in units.values()) and len(UNITS) > 10


def test_jobs_and_dask_give_identical_rows(serial, short_case, tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is in the dev extra")
    reference = load_samples(serial[0])
    _study(short_case, tmp_path / "local", seed=7, jobs=2, limits=[parse_limit("t_ds_ss>1.5")])
    pd.testing.assert_frame_equal(load_samples(tmp_path / "local"), reference)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        s = _study(short_case, tmp_path / "dask", seed=7, dask_scheduler=cluster.scheduler_address,
                   limits=[parse_limit("t_ds_ss>1.5")])
    assert s.n_computed == 8
    pd.testing.assert_frame_equal(load_samples(tmp_path / "dask"), reference)
    assert (tmp_path / "dask" / "samples.csv").read_bytes() == (serial[0] / "samples.csv").read_bytes()
    a, b = (json.loads((d / "summary.json").read_text()) for d in (tmp_path / "dask", serial[0]))
    for key in ("metrics", "limits", "sensitivity", "tolerances", "units"):
        assert a[key] == b[key], key


def test_the_seed_fixes_the_sample(short_case, serial, tmp_path):
    case = load_case(short_case)
    tols = check_tolerances(case, [parse_tolerance(t) for t in TOLS])
    from designcalc.uncertainty.study import design_values

    a = design_values(tols, 8, "lhs", "rank", 7)
    np.testing.assert_array_equal(a, design_values(tols, 8, "lhs", "rank", 7))
    assert not np.array_equal(a, design_values(tols, 8, "lhs", "rank", 8))
    ref = load_samples(serial[0])
    np.testing.assert_array_equal(ref[["inertia.J [kg*m^2]", "damper.hysteresis_scale [-]"]].to_numpy(), a)
    s = design_values(tols, 8, "sobol", "rank", 7)
    assert s.shape == (8, 2) and not np.array_equal(s, a)


def test_resume_keeps_finished_samples(serial, short_case, tmp_path):
    from designcalc.uncertainty.study import MANIFEST, POINTS

    src, _ = serial
    out = tmp_path / "resume"
    out.mkdir()
    shutil.copy(src / MANIFEST, out / MANIFEST)
    rows = [json.loads(line) for line in (src / POINTS).read_text().splitlines()]
    first = next(r for r in rows if r["point"] == 3)
    first["natural_period"] = 123.0  # a sentinel: kept only if sample 3 is not recomputed
    (out / POINTS).write_text(json.dumps(first) + "\n" + '{"point": 5, "sta')
    s = _study(short_case, out, seed=7, jobs=1, limits=[parse_limit("t_ds_ss>1.5")])
    assert (s.n_from_disk, s.n_computed) == (1, 7)
    df = load_samples(out)
    ref = load_samples(src)
    assert df["natural_period [s]"][3] == 123.0
    ref.loc[3, "natural_period [s]"] = 123.0
    pd.testing.assert_frame_equal(df, ref)
    again = _study(short_case, out, seed=7, jobs=1)
    assert (again.n_from_disk, again.n_computed) == (8, 0)
    with pytest.raises(InputError, match="different uncertainty study"):
        _study(short_case, out, seed=8, jobs=1)


def test_saltelli_design_gives_sobol_indices(short_case, tmp_path):
    s = _study(short_case, tmp_path, samples=8, seed=1, jobs=1, sensitivity="sobol")
    assert s.n_rows == 8 * (2 + 2)
    df = load_samples(tmp_path)
    assert list(df["matrix"][:4]) == ["A", "AB:inertia.J", "AB:damper.hysteresis_scale", "B"]
    # AB_j takes column j from B and the others from A
    a, ab1, ab2, b = (df.iloc[k, 2:4].to_numpy(dtype=float) for k in range(4))
    np.testing.assert_array_equal(ab1, [b[0], a[1]])
    np.testing.assert_array_equal(ab2, [a[0], b[1]])
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["sensitivity"]["method"] == "sobol" and doc["samples"]["n_statistics"] == 16
    _validate_summary(doc)
    tp = doc["sensitivity"]["indices"]["natural_period"]
    # tau_n depends on J only: its total index for the hysteresis is 0 (exactly: AB_2 rows equal A)
    assert tp["damper.hysteresis_scale"]["ST"] == 0.0 and tp["inertia.J"]["ST"] > 0.5
    assert doc["units"]['sensitivity.indices.natural_period["inertia.J"].S1'] == "-"
    # a metric without a value in some runs has no Sobol' indices, and the rank correlations instead
    sens = doc["sensitivity"]
    partial = [m for m, why in sens["missing"].items() if why != "constant over the sample"]
    assert partial and set(partial) <= set(sens["rank_fallback"]) | {
        m for m in partial if doc["metrics"][m]["n_valid"] < 4}
    for m in partial:
        assert m not in sens["indices"] and "every run" in sens["missing"][m]
    # the regime map uses the independent rows A and B only
    from designcalc.cli.report import read_regime_map

    rmap = read_regime_map(tmp_path, load_case(short_case), doc)
    assert (rmap.n_runs, rmap.n_ab, rmap.count.sum()) == (16, 16, 16)


# ------------------------------------------------------------------------------ refusals
def test_normal_tolerances_are_truncated_at_the_validity_bound_or_refused(short_case):
    case = load_case(short_case)
    (t,) = check_tolerances(case, [parse_tolerance("damper.hysteresis_scale=relative-normal:30%")])
    tr = t.truncation
    assert tr.low_reason == "validity" and 0 <= tr.low < 1e-12 and tr.high_reason == "8 SD"
    from scipy import stats

    assert tr.mass == pytest.approx(stats.norm.cdf(-1 / 0.3), rel=1e-9)  # 4.3e-4 of the parts
    assert t.ppf(np.array([0.0]))[0] >= 0  # no negative friction is ever drawn
    with pytest.raises(InputError, match="% of the parts where the case is invalid"):
        check_tolerances(case, [parse_tolerance("inertia.J=normal:2.92:2")])


@pytest.mark.parametrize("args, field", [
    (["--tolerance", "inertia.K=normal:1:0.1"], "--tolerance"),  # unknown path
    (["--tolerance", "inertia.J=gauss:1:0.1"], "--tolerance"),  # unknown distribution
    (["--tolerance", "inertia.J=normal:3"], "--tolerance"),  # missing SD
    (["--tolerance", "inertia.J=normal:3:0"], "--tolerance"),  # SD <= 0
    (["--tolerance", "inertia.J=normal:3:-0.1"], "--tolerance"),
    (["--tolerance", "inertia.J=uniform:3:2"], "--tolerance"),  # LOW >= HIGH
    (["--tolerance", "inertia.J=uniform:3:3"], "--tolerance"),
    (["--tolerance", "inertia.J=triangular:2:4:3"], "--tolerance"),  # MODE outside
    (["--tolerance", "inertia.J=uniform:-1:3"], "--tolerance"),  # support leaves the valid range
    (["--tolerance", "inertia.J=normal:3 N*m:0.1"], "--tolerance"),  # wrong unit
    (["--tolerance", "inertia.J=relative-normal:5"], "--tolerance"),  # no %
    (["--tolerance", "inertia.J=relative-normal:0%"], "--tolerance"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--tolerance", "inertia.J=normal:3:0.2"], "--tolerance"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--samples", "0"], "--samples"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--samples", "-5"], "--samples"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--samples", "1000000000"], "--samples"),  # absurd
    (["--tolerance", "inertia.J=normal:3:0.1", "--samples", "200000"], "--samples"),  # above the default cap
    (["--tolerance", "inertia.J=normal:3:0.1", "--samples", "100", "--sensitivity", "sobol"], "--samples"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--samples", "100", "--sampling", "sobol"], "--samples"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--sampling", "grid"], "--sampling"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--limit", "t_ss_ni=3"], "--limit"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--limit", "nonsense>3"], "--limit"),
    (["--tolerance", "inertia.J=normal:3:0.1", "--seed", "-1"], "--seed"),
])
def test_bad_input_exits_2_with_one_line(short_case, tmp_path, capsys, args, field):
    argv = ["uncertainty", str(short_case), "--out", str(tmp_path / "o")] + args
    if "--samples" not in args:
        argv += ["--samples", "4"]
    assert main(argv + ["--jobs", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert f"field '{field}'" in err, err
    assert not (tmp_path / "o" / "samples.points.jsonl").exists()


def test_cli_runs_and_notes_the_truncation(short_case, tmp_path, capsys):
    out = tmp_path / "cli"
    code = main(["uncertainty", str(short_case), "--tolerance", "damper.hysteresis_scale=relative-normal:30%",
                 "--samples", "4", "--seed", "2", "--jobs", "1", "--limit", "t_ss_ni>2", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "truncated where the case is invalid" in text and "4 runs" in text
    for name in ("samples.csv", "samples.parquet", "summary.json"):
        assert (out / name).exists()
    doc = json.loads((out / "summary.json").read_text())
    assert doc["tolerances"][0]["truncation"]["low_reason"] == "validity"


# ------------------------------------------------------------------------------ report section
def test_report_section_from_the_summary(serial, short_case, tmp_path):
    from designcalc.report import render_html
    from designcalc.report.sections.uncertainty import sentence

    out, _ = serial
    doc = json.loads((out / "summary.json").read_text())
    lim = doc["limits"][0]
    text = sentence(doc, lim)
    assert text.startswith(f"transition DS → SS t̄(DS→SS) > 1.5 in {100 * lim['probability']:.0f} % of builds")
    # a plain design: the strongest rank correlation, not a variance share, and said so
    assert "Spearman" in text and "variance" not in text
    html = render_html(load_case(short_case), {"uncertainty": doc})
    assert "Tolerances and robustness" in html and "flywheel inertia J" in html and "Metric bands" in html
    assert "sensitivity bar chart" in html
    # the designer's sentence on the report's first page (the results summary)
    summary = html[html.index('id="summary"'):html.index("Provenance")]
    assert "Tolerances and robustness" in summary and "of builds" in summary
    # a Saltelli summary gives the variance sentence
    sobol = json.loads(json.dumps(doc))
    sobol["sensitivity"] = {"method": "sobol", "indices": {"t_ds_ss": {
        "inertia.J": {"S1": 0.1, "S1_conf": 0.02, "ST": 0.15, "ST_conf": 0.03},
        "damper.hysteresis_scale": {"S1": 0.81, "S1_conf": 0.05, "ST": 0.86, "ST_conf": 0.04}}}, "missing": {}}
    assert "81 % of its variance comes from hysteresis scale factor alone" in sentence(sobol, lim)


def test_report_refuses_a_study_of_another_case(serial, tmp_path, capsys):
    out, _ = serial
    code = main(["report", str(ROOT / "cases" / "krak2016-single.toml"), "--uncertainty", str(out),
                 "--out", str(tmp_path / "r")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "field '--uncertainty'" in err and "another case file" in err


def test_report_section_draws_the_regime_map(serial, short_case, tmp_path, capsys):
    """The regime map from the study's samples (designcalc.uncertainty.regime_map, tested on a known
    answer in tests/test_regime_map.py) is drawn with its caption; a bad --regime-map exits 2."""
    from designcalc.cli.report import read_regime_map
    from designcalc.report import render_html

    out, _ = serial
    case = load_case(short_case)
    doc = json.loads((out / "summary.json").read_text())
    m = read_regime_map(out, case, doc)  # default: the two tolerances t_ss_ni is most sensitive to
    assert {m.x_path, m.y_path} == {"inertia.J", "damper.hysteresis_scale"}
    assert m.shape == (2, 2) and m.count.sum() == 8  # 8 runs: 2 quantile bins a parameter
    assert [lim.spec for lim in m.limits] == ["t_ds_ss>1.5"]
    html = render_html(case, {"uncertainty": doc, "uncertainty_map": m})
    assert "regime map of the DS, SS and NI durations" in html and "regime map of the probabilities" in html
    assert "Regime map: mean duration of each regime" in html and "2 × 2 cells: quantile bins" in html
    from test_report import forwarding_problems, html_text

    assert forwarding_problems(html_text(html)) == []
    one = json.loads(json.dumps(doc))
    one["tolerances"] = one["tolerances"][:1]
    assert "No regime map: the study has one tolerance" in render_html(
        case, {"uncertainty": one, "uncertainty_map": read_regime_map(out, case, one)})
    code = main(["report", str(short_case), "--uncertainty", str(out), "--regime-map", "inertia.J,inertia.K",
                 "--out", str(tmp_path / "r")])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "field '--regime-map'" in err and "not a tolerance of the study" in err
