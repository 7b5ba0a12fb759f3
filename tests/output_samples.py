"""Every verb run once on a shipped case (short where the suite already shortens), for the output
contract: the JSON documents and CSV files each verb writes (``tests/test_output_schemas.py``
validates them; ``docs/schemas/generate.py`` writes the JSON Schemas from them).

``FAST`` runs take a few seconds each; ``SLOW`` ones (the fit and the two diagnoses) tens of seconds.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"
sys.path.insert(0, str(Path(__file__).resolve().parent))


def _short(text: str, duration: str) -> str:
    return re.sub(r'duration = "[^"]*"', f'duration = "{duration}"', text)


def _main(args, expect: int = 0):
    from designcalc.cli import main

    code = main([str(a) for a in args])
    assert code == expect, f"designcalc {' '.join(map(str, args))} exited {code}"


def _simulate_sdof(tmp: Path) -> Path:
    _main(["simulate", CASES / "krak2016-single.toml", "--out", tmp])
    return tmp


def _simulate_chain(tmp: Path) -> Path:
    case = tmp / "chain.toml"
    case.write_text(_short((CASES / "saleh2015-a1-3dof.toml").read_text(), "0.05 s"))
    _main(["simulate", case, "--out", tmp / "out", "--method", "reference"])  # energy balance on
    return tmp / "out"


def _simulate_gears(tmp: Path) -> Path:
    case = tmp / "truck.toml"
    case.write_text(_short((CASES / "li2015-truck-4dof.toml").read_text(), "0.02 s"))
    _main(["simulate", case, "--out", tmp / "out"])
    return tmp / "out"


def _runup(tmp: Path) -> Path:
    _main(["runup", CASES / "li2015-fig7-th005.toml", "--out", tmp])
    return tmp


def _runup_startup(tmp: Path) -> Path:
    """The dimensional run-up of a chain start-up with a measured flywheel speed record."""
    _main(["runup", CASES / "li2015-startup-measured.toml", "--out", tmp])
    return tmp


def _size(tmp: Path) -> Path:
    _main(["size", CASES / "krak2016-rig.toml", "--out", tmp])
    return tmp


def _size_infeasible(tmp: Path) -> Path:
    """A rig whose requirements conflict: exit 2, and sizing.json says why (``infeasibility``)."""
    case = tmp / "rig.toml"
    case.write_text((CASES / "krak2016-rig.toml").read_text().replace('min_flexural_frequency = "100 Hz"',
                                                                      'min_flexural_frequency = "2000 Hz"'))
    _main(["size", case, "--out", tmp / "out"], expect=2)
    return tmp / "out"


def _modal_chain(tmp: Path) -> Path:
    _main(["modal", CASES / "saleh2015-a1-3dof.toml", "--out", tmp])
    return tmp


def _modal_sdof(tmp: Path) -> Path:
    _main(["modal", CASES / "krak2016-single.toml", "--out", tmp])
    return tmp


def _loop(tmp: Path) -> Path:
    from test_damper_fit import DAMPERS, simulate_loop, write_loop

    angle, torque = simulate_loop(DAMPERS["clearance-preload"], 2, 8141)
    return write_loop(tmp / "loop.csv", angle, torque)


def _damper_fit(tmp: Path) -> Path:
    _main(["damper", "fit", _loop(tmp), "--out", tmp / "out", "--stages", "3"])  # stages_requested: a number
    return tmp / "out"


def _damper_fit_auto(tmp: Path) -> Path:
    _main(["damper", "fit", _loop(tmp), "--out", tmp / "out"])  # the stage count by evidence (BIC)
    return tmp / "out"


def _sweep(tmp: Path) -> Path:
    _main(["sweep", CASES / "krak2016-single.toml", "--vary", "inertia.J=2.5:3.5:2",
           "--vary", "excitation.initial_torque=900 N*m:1000 N*m:2", "--out", tmp, "--jobs", "1"])
    return tmp


def _sweep_runup(tmp: Path) -> Path:
    _main(["sweep", CASES / "li2015-fig7-th005.toml", "--vary", "runup.sweep_rate=0.001:0.002:2",
           "--out", tmp, "--jobs", "1"])
    return tmp


def _fit(tmp: Path) -> Path:
    from test_fit import CASE, _targets_text, _variant_metrics

    targets = tmp / "targets.toml"
    text = _targets_text(_variant_metrics(), generations=3)
    text = text.replace("sigma = 0.2\n", "sigma = 0.2\nheld_out = true\n", 1)  # chi2_held_out: a number
    targets.write_text(text)
    _main(["fit", CASE, "--targets", targets, "--out", tmp / "out", "--seed", "3"])
    return tmp / "out"


def _diagnose(tmp: Path) -> Path:
    import diagnosis_synth as synth

    text, frame, _ = synth.scenario(41, "coulomb_friction", 0.01, 0.8)
    _, out = synth.cli_diagnose(tmp, text, frame)
    return out


def _diagnose_metrics(tmp: Path) -> Path:
    doc = json.loads((_simulate_sdof(tmp / "sim") / "metrics.json").read_text())
    lines = ['[measurement]\nacceleration = "forward-difference"\n']
    for k in range(1, 4):  # a rig 5 % livelier than the case, its SS->NI 10 % earlier
        v = 1.05 * doc["p2p_alpha_norm"][k - 1]
        lines.append(f'[[target]]\nmetric = "p2p_alpha_norm"\nindex = {k}\nvalue = {v!r}\nsigma = {0.02 * v!r}\n'
                     f'held_out = {"true" if k == 3 else "false"}\n')
    lines.append(f'[[target]]\nmetric = "t_ss_ni"\nvalue = {0.9 * doc["t_ss_ni"]!r}\nsigma = 0.2\nheld_out = true\n')
    metrics = tmp / "metrics.toml"
    metrics.write_text("\n".join(lines))
    _main(["diagnose", CASES / "krak2016-single.toml", "--measured-metrics", metrics, "--out", tmp / "out"])
    return tmp / "out"


#: sample name -> (run function, {file: output name of the unit tables, None for a CSV without one})
FAST = {
    "simulate-sdof": (_simulate_sdof, {"metrics.json": "metrics-sdof-step", "timeseries.csv": None,
                                       "events.csv": None}),
    "simulate-chain": (_simulate_chain, {"metrics.json": "metrics-chain", "timeseries.csv": None,
                                         "events.csv": None}),
    "runup": (_runup, {"runup.json": "runup", "timeseries.csv": None}),
    "runup-startup": (_runup_startup, {"runup.json": "runup-startup", "timeseries.csv": None}),
    "size": (_size, {"sizing.json": "sizing", "sizing_grid.csv": None}),
    "size-infeasible": (_size_infeasible, {"sizing.json": "sizing"}),
    "modal-chain": (_modal_chain, {"modal.json": "modal"}),
    "modal-sdof": (_modal_sdof, {"modal.json": "modal"}),
    "damper-fit": (_damper_fit, {"damper_fit.json": "damper-fit"}),
    "sweep": (_sweep, {"sweep.manifest.json": "sweep-manifest", "sweep.csv": None}),
}
SLOW = {
    "damper-fit-auto": (_damper_fit_auto, {"damper_fit.json": "damper-fit"}),
    "sweep-runup": (_sweep_runup, {"sweep.manifest.json": "sweep-manifest", "sweep.csv": None}),
    "simulate-gears": (_simulate_gears, {"metrics.json": "metrics-chain", "timeseries.csv": None,
                                         "events.csv": None}),
    "fit": (_fit, {"fit.json": "fit"}),
    "diagnose": (_diagnose, {"diagnosis.json": "diagnosis"}),
    "diagnose-metrics": (_diagnose_metrics, {"diagnosis.json": "diagnosis-metrics"}),
}


def run_sample(name: str, tmp: Path) -> dict:
    """Run one sample into ``tmp``: ``{file: (path, output name or None)}``."""
    func, files = {**FAST, **SLOW}[name]
    tmp.mkdir(parents=True, exist_ok=True)
    out = func(tmp)
    return {f: (out / f, output) for f, output in files.items()}
