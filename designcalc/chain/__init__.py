"""Lumped torsional chains: elements, model, event-segmented solver, modal analysis, signals.

* :mod:`designcalc.chain.elements`: inertias, prescribed motions, couplings, loads;
* :mod:`designcalc.chain.model`: :class:`ChainModel` (linear pieces, statics, rigid reduction);
* :mod:`designcalc.chain.solver`: :func:`simulate_chain` (located events, DOP853 reference);
* :mod:`designcalc.chain.kernels`: the compiled exact fast path (matrix exponentials per mode);
* :mod:`designcalc.chain.modal`: linearization per clutch stage, modes, closed forms;
* :mod:`designcalc.chain.metrics`, :mod:`designcalc.chain.predamper`: rattle metrics, STFT, sweeps.
"""

from .elements import (AppliedTorque, ClearanceContact, ClutchDamperCoupling, DragTorque, GearMesh, Inertia,
                       SpeedProfile, Spring, ViscousDamper)
from .model import ChainModel, reduce_rigid


def __getattr__(name):
    # the solver (scipy.integrate, ~0.6 s of imports) is loaded on first use, not when a case
    # file of any kind is read (the case loaders import the chain elements)
    if name == "simulate_chain":
        from .solver import simulate_chain

        return simulate_chain
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["AppliedTorque", "ClearanceContact", "ClutchDamperCoupling", "DragTorque", "GearMesh",
           "Inertia", "SpeedProfile", "Spring", "ViscousDamper", "ChainModel", "reduce_rigid",
           "simulate_chain"]
