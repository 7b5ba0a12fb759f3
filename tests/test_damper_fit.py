"""``designcalc damper fit`` and ``damper plot``: a measured quasi-static loop is recovered.

Validation: the loops come from an independent simulator written here with its own equations (a
stage table, not :class:`designcalc.elements.damper.ClutchDamper`): a known multi-stage damper
(clearance, pre-damper, preload, main stage, stopper) driven quasi-statically by a triangular
angle sweep, T = T_K(θ) + H(θ) sgn(θ̇) (Krak 2016, Eq. 16 without rate terms), plus Gaussian
torque noise of 0.5 % of the torque range; one and two cycles; the seeds were not used while the
method was developed.

Tolerances (the issue's): T_K within 2 % of its range everywhere on the measured range, H within
15 % per stage, the right number of stages. Where they come from: with noise σ = 0.5 % of the
torque range, a stage of n_s samples gives SE(H) ≈ σ/√n_s; the dampers below are chosen so that
15 % of every H is at least 4 SE with one cycle (the tightest, the short and clearance stages, are
noted at the dampers). The elastic curve is a least-squares line per stage, SE ≈ σ/√n_s, a few
hundredths of a percent of the range: the 2 % test checks that the knots and preloads are found.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from designcalc.cli import main
from designcalc.elements.loopfit import MAX_STAGES, branch_directions, fit_loop
from designcalc.files.cases import parse_case
from designcalc.files.loop import read_loop

from conftest import CASES

DEG = math.pi / 180

# Dampers as stage tables: (lower [deg], upper [deg], T_K at lower [N·m], T_K at upper [N·m], H [N·m]).
# A preload is a T_K at a stage's lower end above the previous stage's upper end.
DAMPERS = {
    # clearance -2..0.8 deg (H 12 N·m; 2.8 of 23 deg: ~730 samples per cycle, SE(H) ~ 0.45 N·m with
    # σ ~ 12 N·m: 15 % of H = 1.8 N·m = 4 SE), pre-damper, preload 200 N·m at 8 deg, main stage
    "clearance-preload": [(-8.0, -5.0, -900.0, -250.0, 35.0), (-5.0, -2.0, -250.0, 0.0, 20.0),
                          (-2.0, 0.8, 0.0, 0.0, 12.0), (0.8, 8.0, 0.0, 150.0, 10.0),
                          (8.0, 15.0, 350.0, 1500.0, 30.0)],
    # no clearance; a coast preload of 110 N·m at -2.5 deg; soft stage through 0
    "coast-preload": [(-7.0, -2.5, -800.0, -150.0, 25.0), (-2.5, 4.0, -40.0, 90.0, 12.0),
                      (4.0, 11.0, 90.0, 900.0, 22.0)],
    # short coast stage (1.3 deg, ~420 samples per cycle, SE ~ 0.55 N·m: 15 % of 15 N·m = 4 SE),
    # clearance -1.2..1.2 deg (H 12 N·m, 4.6 SE), pre-damper, main, stopper from 13 deg
    "clearance-stopper": [(-2.5, -1.2, -120.0, 0.0, 15.0), (-1.2, 1.2, 0.0, 0.0, 12.0),
                          (1.2, 6.0, 0.0, 100.0, 9.0), (6.0, 13.0, 100.0, 900.0, 20.0),
                          (13.0, 16.0, 900.0, 2000.0, 20.0)],
}
SAMPLES_PER_CYCLE = 6000


def true_curves(stages, angle_deg):
    """T_K [N·m] and H [N·m] of a stage table at angles [deg] (right-continuous at a preload)."""
    a = np.asarray(angle_deg, dtype=float)
    tk, h = np.empty_like(a), np.empty_like(a)
    for n, (lo, hi, t_lo, t_hi, hh) in enumerate(stages):
        inside = (a >= (lo if n else -np.inf)) & (a < (hi if n < len(stages) - 1 else np.inf))
        tk[inside] = t_lo + (t_hi - t_lo) * (a[inside] - lo) / (hi - lo)
        h[inside] = hh
    return tk, h


def simulate_loop(stages, cycles: int, seed: int, noise: float = 0.005):
    """A quasi-static test: θ swept 0 -> max -> min -> 0 per cycle at constant rate, sampled
    uniformly in time from a random phase; T = T_K(θ) + H(θ) sgn(θ̇) + noise [deg, N·m]."""
    rng = np.random.default_rng(seed)
    lo, hi = stages[0][0], stages[-1][1]
    path = np.array([0.0] + [hi, lo, 0.0] * cycles)
    legs = np.abs(np.diff(path))
    ends = np.concatenate([[0.0], np.cumsum(legs)])
    n = SAMPLES_PER_CYCLE * cycles
    s = (np.arange(n) + rng.uniform()) * ends[-1] / n  # distance travelled [deg]
    leg = np.clip(np.searchsorted(ends, s, side="right") - 1, 0, len(legs) - 1)
    rate_sign = np.sign(np.diff(path))[leg]
    angle = path[leg] + rate_sign * (s - ends[leg])
    tk, h = true_curves(stages, angle)
    torque = tk + rate_sign * h
    torque = torque + rng.normal(0.0, noise * np.ptp(torque), n)
    return angle, torque


def write_loop(path, angle_deg, torque, header=("angle [deg]", "torque [N*m]")):
    lines = [",".join(("time [s]",) + tuple(header))]
    lines += [f"{0.01 * i:.2f},{float(a)!r},{float(t)!r}" for i, (a, t) in enumerate(zip(angle_deg, torque))]
    path.write_text("\n".join(lines) + "\n")
    return path


def elastic_error(fit, stages, angle_deg) -> float:
    """Worst |T_K fitted − T_K true| over the measured range, in % of the true T_K range: at every
    measured angle and on a dense grid, except within one sample gap of a true preload angle (there
    the jump lies between two samples: any place in the gap fits the loop equally)."""
    lo, hi = float(np.min(angle_deg)), float(np.max(angle_deg))
    grid = np.linspace(lo, hi, 20001)
    srt = np.sort(angle_deg)
    gap = float(np.max(np.diff(srt)))
    jumps = [st[0] for prev, st in zip(stages, stages[1:]) if st[2] != prev[3]]
    keep = np.ones(len(grid), dtype=bool)
    for j in jumps:
        keep &= np.abs(grid - j) > gap
    pts = np.concatenate([angle_deg, grid[keep]])
    true, _ = true_curves(stages, pts)
    fitted = fit.elastic_torque(pts * DEG)
    span = np.ptp(true_curves(stages, grid)[0])
    return 100.0 * float(np.max(np.abs(fitted - true))) / span


def hysteresis_errors(fit, stages) -> list[float]:
    """Fitted H at the middle of each true stage against the true H [%]."""
    out = []
    for lo, hi, _, _, h in stages:
        mid = 0.5 * (lo + hi)
        out.append(100.0 * (float(fit.hysteresis(mid * DEG)) / h - 1.0))
    return out


RECOVERY = [(name, cycles, seed) for n, name in enumerate(DAMPERS) for cycles, seed in
            ((1, 8101 + 10 * n), (2, 8102 + 10 * n))]


@pytest.mark.parametrize("name, cycles, seed", RECOVERY)
def test_loop_is_recovered(name, cycles, seed):
    stages = DAMPERS[name]
    angle, torque = simulate_loop(stages, cycles, seed)
    fit = fit_loop(angle * DEG, torque)
    worst_h = hysteresis_errors(fit, stages)
    err = elastic_error(fit, stages, angle)
    print(f"{name} cycles={cycles} seed={seed}: stages {fit.n_stages}/{len(stages)}, elastic {err:.2f} % of range, "
          f"H errors {[round(e, 1) for e in worst_h]} %")
    assert fit.n_stages == len(stages)
    assert err <= 2.0
    assert max(abs(e) for e in worst_h) <= 15.0
    has_clearance = any(t_lo == t_hi == 0.0 for _, _, t_lo, t_hi, _ in stages)
    assert (fit.clearance is not None) == has_clearance
    if has_clearance:
        lo, hi = next((a, b) for a, b, t_lo, t_hi, _ in stages if t_lo == t_hi == 0.0)
        assert fit.clearance[0] / DEG == pytest.approx(lo, abs=0.25)  # a kink of a soft stage: ~0.1 deg
        assert fit.clearance[1] / DEG == pytest.approx(hi, abs=0.25)
    # a preload is found where there is one, with its jump within 15 %
    for prev, st in zip(stages, stages[1:]):
        if st[2] != prev[3]:
            stage = min(fit.stages, key=lambda s: abs(s.lower.value / DEG - st[0]))
            assert stage.lower.value / DEG == pytest.approx(st[0], abs=0.05)
            assert stage.preload is not None and stage.preload.value == pytest.approx(st[2] - prev[3], rel=0.15)


def test_branches_follow_the_sign_of_the_angle_rate():
    angle, _ = simulate_loop(DAMPERS["coast-preload"], 2, 5)
    direction, reversals = branch_directions(angle * DEG)
    assert len(reversals) == 4  # up, down, up, down, up: 2 cycles of 0 -> max -> min -> 0
    rate = np.sign(np.gradient(angle))
    inner = np.ones(len(angle), dtype=bool)
    for r in reversals:
        inner[max(r - 1, 0):r + 2] = False
    assert np.all(direction[inner] == rate[inner])


def test_stages_n_is_honoured():
    angle, torque = simulate_loop(DAMPERS["clearance-preload"], 1, 8131)
    for n in (1, 3, 7):
        fit = fit_loop(angle * DEG, torque, stages=n)
        assert fit.n_stages == n and fit.requested == n


# ---------------------------------------------------------------------------------- command line
@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """One ``damper fit`` run on a two-cycle loop of the clearance-preload damper."""
    tmp = tmp_path_factory.mktemp("fit")
    stages = DAMPERS["clearance-preload"]
    angle, torque = simulate_loop(stages, 2, 8141)
    loop = write_loop(tmp / "loop.csv", angle, torque)
    out = tmp / "out"
    code = main(["damper", "fit", str(loop), "--out", str(out)])
    return code, loop, out, stages, angle


def test_cli_fit_writes_the_three_outputs(fitted):
    code, loop, out, stages, angle = fitted
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["damper.toml", "damper_fit.json", "damper_fit.svg"]
    doc = json.loads((out / "damper_fit.json").read_text())
    assert doc["stages_chosen"] == len(stages) and doc["stages_requested"] == "auto"
    assert [c["stages"] for c in doc["evidence"]["candidates"]][:len(stages)] == list(range(1, len(stages) + 1))
    best = min(doc["evidence"]["candidates"], key=lambda c: c["bic"])
    assert best["stages"] == len(stages) and best["delta_bic"] == 0
    for st in doc["stages"]:
        for key, unit in (("angle_from", "deg"), ("angle_to", "deg"), ("stiffness", "N*m/deg"),
                          ("hysteresis", "N*m")):
            assert set(st[key]) == {"value", "se", "unit"} and st[key]["unit"] == unit
            assert st[key]["se"] >= 0
    assert doc["stages"][4]["preload"]["unit"] == "N*m"
    assert doc["stages"][4]["preload"]["value"] == pytest.approx(200.0, rel=0.15)
    assert doc["clearance"]["from"] == pytest.approx(-2.0, abs=0.25)
    assert doc["residual_rms"]["value"] == pytest.approx(0.005 * (1500 + 30 + 900 + 35), rel=0.2)
    svg = (out / "damper_fit.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "</svg>" in svg
    assert not list(out.glob(".*.tmp"))


def test_damper_toml_loads_as_a_case_damper(fitted):
    _, _, out, stages, angle = fitted
    text = (out / "damper.toml").read_text()
    table = tomllib.loads(text)["damper"]
    assert set(table) == {"elastic", "hysteresis"}
    assert table["elastic"][0][0].endswith(" deg") and table["elastic"][0][1].endswith(" N*m")
    base = (CASES / "krak2016-single.toml").read_text()
    start, end = base.index("[damper]"), base.index("[excitation]")
    case = parse_case(base[:start] + text + "\n" + base[end:], "embedded.toml")
    damper = case.model.damper
    grid = np.linspace(angle.min(), angle.max(), 500)
    true_tk, true_h = true_curves(stages, grid)
    keep = np.abs(grid - 8.0) > 0.05  # the preload's gap
    err = np.abs(damper.elastic_torque(grid * DEG) - true_tk)[keep]
    assert np.max(err) <= 0.02 * np.ptp(true_tk)


def test_cli_stages_n_is_honoured(tmp_path, fitted):
    _, loop, _, _, _ = fitted
    out = tmp_path / "out3"
    assert main(["damper", "fit", str(loop), "--out", str(out), "--stages", "3"]) == 0
    doc = json.loads((out / "damper_fit.json").read_text())
    assert doc["stages_chosen"] == 3 and doc["stages_requested"] == 3 and len(doc["stages"]) == 3


def _bad(tmp_path, capsys, args, field):
    out = tmp_path / "never"
    code = main(args + ["--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"'{field}'" in lines[0], lines[0]
    assert not out.exists()  # refused before the output directory is touched
    return lines[0]


def _good_rows(n=200):
    angle, torque = simulate_loop(DAMPERS["coast-preload"], 1, 3)
    idx = np.linspace(0, len(angle) - 1, n).astype(int)
    return angle[idx], torque[idx]


@pytest.mark.parametrize("header, field", [
    (("angle [deg]", "moment [N*m]"), "torque"),                  # missing column
    (("twist [deg]", "torque [N*m]"), "angle"),
    (("angle", "torque [N*m]"), "angle"),                         # angle unit missing
    (("angle [deg]", "torque"), "torque"),                        # no unit in a header
    (("angle [N*m]", "torque [N*m]"), "angle"),                   # a unit of the wrong kind
    (("angle [deg]", "torque [N*m/deg]"), "torque"),
])
def test_bad_headers_exit_2(tmp_path, capsys, header, field):
    a, t = _good_rows()
    loop = write_loop(tmp_path / "loop.csv", a, t, header)
    line = _bad(tmp_path, capsys, ["damper", "fit", str(loop)], field)
    assert str(loop) in line


@pytest.mark.parametrize("cell, field", [("nan", "angle[7]"), ("inf", "angle[7]"), ("", "angle[7]"),
                                         ("12,5", None), ("abc", "angle[7]")])
def test_non_finite_values_exit_2(tmp_path, capsys, cell, field):
    a, t = _good_rows()
    loop = write_loop(tmp_path / "loop.csv", a, t)
    rows = loop.read_text().splitlines()
    parts = rows[8].split(",")
    parts[1] = cell
    rows[8] = ",".join(parts)
    loop.write_text("\n".join(rows) + "\n")
    if field is None:  # an extra cell: the row no longer parses as CSV of the header's width
        code = main(["damper", "fit", str(loop), "--out", str(tmp_path / "never")])
        assert code == 2 and not (tmp_path / "never").exists()
        return
    line = _bad(tmp_path, capsys, ["damper", "fit", str(loop)], field)
    assert "row 9" in line


def test_too_few_samples_and_no_reversal_exit_2(tmp_path, capsys):
    a, t = _good_rows(19)
    loop = write_loop(tmp_path / "short.csv", a, t)
    assert "at least 20" in _bad(tmp_path, capsys, ["damper", "fit", str(loop)], "angle")
    ramp = np.linspace(-5.0, 10.0, 300)
    loop = write_loop(tmp_path / "ramp.csv", ramp, 50.0 * ramp)
    assert "never reverses" in _bad(tmp_path, capsys, ["damper", "fit", str(loop)], "angle")
    loop = write_loop(tmp_path / "rad.csv", _good_rows()[0] * 50, _good_rows()[1], ("angle [rad]", "torque [N*m]"))
    assert "half a turn" in _bad(tmp_path, capsys, ["damper", "fit", str(loop)], _first_far(loop))
    missing = tmp_path / "missing.csv"
    assert "not found" in _bad(tmp_path, capsys, ["damper", "fit", str(missing)], "LOOP.csv")


def _first_far(loop) -> str:
    rows = loop.read_text().splitlines()[1:]
    i = next(i for i, r in enumerate(rows) if abs(float(r.split(",")[1])) > math.pi)
    return f"angle[{i}]"


@pytest.mark.parametrize("stages", ["0", str(MAX_STAGES + 1), "many", "-2"])
def test_stages_out_of_range_exit_2(tmp_path, capsys, stages):
    a, t = _good_rows()
    loop = write_loop(tmp_path / "loop.csv", a, t)
    _bad(tmp_path, capsys, ["damper", "fit", str(loop), "--stages", stages], "--stages")


def test_more_stages_than_the_loop_holds_exit_2(tmp_path, capsys):
    a, t = _good_rows(40)
    loop = write_loop(tmp_path / "loop.csv", a, t)
    assert "at most" in _bad(tmp_path, capsys, ["damper", "fit", str(loop), "--stages", str(MAX_STAGES)], "--stages")


def test_existing_output_directory_is_untouched_on_bad_input(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "damper.toml").write_text("previous\n")
    loop = write_loop(tmp_path / "loop.csv", *_good_rows(10))
    assert main(["damper", "fit", str(loop), "--out", str(out)]) == 2
    assert (out / "damper.toml").read_text() == "previous\n" and len(list(out.iterdir())) == 1


def test_reader_converts_units(tmp_path):
    a, t = _good_rows()
    deg = read_loop(write_loop(tmp_path / "deg.csv", a, t))
    rad = read_loop(write_loop(tmp_path / "rad.csv", a * DEG, t / 1000.0, ("Angle (rad)", "TORQUE [kN*m]")))
    np.testing.assert_allclose(rad.angle, deg.angle, rtol=1e-12)
    np.testing.assert_allclose(rad.torque, deg.torque, rtol=1e-12)
    assert deg.angle_unit == "deg" and rad.torque_unit == "kN*m"


# ---------------------------------------------------------------------------------- damper plot
@pytest.mark.parametrize("case, n", [("krak2016-single.toml", 1), ("krak2016-rig.toml", 1),
                                     ("saleh2015-a1-3dof.toml", 1)])
def test_damper_plot_of_cases(tmp_path, case, n):
    out = tmp_path / "plot"
    assert main(["damper", "plot", str(CASES / case), "--out", str(out)]) == 0
    svg = (out / "damper.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and svg.count("</svg>") == 1


def test_damper_plot_of_a_case_without_damper_exits_2(tmp_path, capsys):
    runup = next(p for p in sorted(CASES.glob("li2015-fig7-*.toml")))
    _bad(tmp_path, capsys, ["damper", "plot", str(runup)], "case.model")


def test_shuffled_loop_is_refused_as_not_in_test_order(tmp_path, capsys):
    """Issue 26 item 7: a loop whose rows were shuffled was fitted with every H = 0 and exit 0. Its
    angle reverses at nearly every row; a loop in test order reverses only at its turning points."""
    a, t = _good_rows()
    order = np.random.default_rng(2612).permutation(len(a))
    loop = write_loop(tmp_path / "shuffled.csv", a[order], t[order])
    line = _bad(tmp_path, capsys, ["damper", "fit", str(loop)], "angle")
    assert str(loop) in line and "test order" in line
    # the same rows in test order fit (a noisy angle makes no extra reversal)
    assert main(["damper", "fit", str(write_loop(tmp_path / "ordered.csv", a, t)), "--out",
                 str(tmp_path / "ok")]) == 0
