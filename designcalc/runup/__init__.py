"""Run-up / run-down transients of a powertrain with a two-stage clutch damper (Li 2015).

Modules: :mod:`.model` (the [RECON] dimensionless start-up model of Li 2015 and the
flywheel-driven dimensional SDOF), :mod:`.rk4` (fixed-grid RK4 with located events, numba, on the
shared event core of :mod:`designcalc.sdof.events`), :mod:`.simulate` (run a case: the RK4 kernel
or the event-located reference :func:`designcalc.sdof.reference.integrate_events`; envelope,
Emax, Ωp), :mod:`.analysis` (simulation, formula and slow flow of one case), :mod:`.batch` (many
cases in one compiled call), :mod:`.slowflow` (linear passage-through-resonance reference),
:mod:`.averaged` (nonlinear slow flow), :mod:`.formula` (this project's closed-form Emax/Ωp
estimate, with its failure regions as package data ``formula_regions.json``), :mod:`.errormap`
(the formula's error map), :mod:`.startup` (the dimensional run-up of a chain start-up in
engineering units through Li 2015, Eq. 7, mapped to the dimensionless model), :mod:`.equations`
(the models' equations with their citations, for reports).
"""
