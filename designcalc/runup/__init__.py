"""Run-up / run-down transients of a powertrain with a two-stage clutch damper (issue 8).

Modules: :mod:`.model` (the [RECON] dimensionless start-up model of Li 2015 and the
flywheel-driven dimensional SDOF), :mod:`.integrate` (adaptive event-located reference),
:mod:`.fast` (fixed-grid RK4 with located events, numba), :mod:`.simulate` (run a case, envelope,
Emax, Ωp), :mod:`.slowflow` (linear passage-through-resonance reference), :mod:`.formula` (this
project's closed-form Emax/Ωp estimate), :mod:`.report` (data for the case report).
"""
