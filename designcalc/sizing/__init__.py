"""Symbolic sizing of the step-response rig (Krak 2016, Section 3, Eqs. 1–10).

Modules (import them directly; this package imports no sympy on its own):

* :mod:`~designcalc.sizing.equations` — the relations as sympy equations, symbol table, citations;
* :mod:`~designcalc.sizing.derive` — derivations of Eqs. 3, 5 and 6 (cantilever roots);
* :mod:`~designcalc.sizing.dimensions` — dimensional-consistency check;
* :mod:`~designcalc.sizing.solve` — solve any relation for any symbol (cached, lambdified);
* :mod:`~designcalc.sizing.stages` — stage angles and torques from a clutch-damper curve;
* :mod:`~designcalc.sizing.problem` — validated inputs; :mod:`~designcalc.sizing.design` — the
  design procedure and checks; :mod:`~designcalc.sizing.grid` — the sizing grid;
* :mod:`~designcalc.sizing.report` — the JSON document and the report card data.
"""
