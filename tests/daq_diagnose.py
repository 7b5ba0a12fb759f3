"""Diagnose a scenario of the independent DAQ generator (``tests/daq_truth.py``) through the
command line, as a user does: the records and their sidecars written, ``designcalc diagnose
case.toml --measured RUN... --out DIR``, and ``diagnosis.json`` read back. Shared by the tests of
the diagnosis through the measurement chain (the generator itself never imports designcalc)."""

from __future__ import annotations

import dataclasses
import json

import daq_truth as dq
from designcalc.cli import main


def diagnose_scenario(tmp_path, name: str, **changes):
    """(diagnosis.json as a dict, the scenario, its truth) of the full-suite scenario ``name``,
    with ``changes`` to the scenario (e.g. ``sidecar="none"``)."""
    scn = next(s for s in dq.scenarios("full") if s.name == name)
    if changes:
        scn = dataclasses.replace(scn, **changes)
    built = scn.build(tmp_path / "records")
    case = tmp_path / "case.toml"
    case.write_text(built["case_text"])
    out = tmp_path / "out"
    assert main(["diagnose", str(case), "--measured", *map(str, built["files"]), "--out", str(out)]) == 0
    return json.loads((out / "diagnosis.json").read_text()), scn, built["truth"]
