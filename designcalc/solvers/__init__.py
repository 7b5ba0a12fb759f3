"""Integrators. :mod:`.closed_form` and :mod:`.sdof_exact`: exact event-driven solution of the
single-inertia rig; :mod:`.reference`: tight-tolerance event-located and regularized solutions
with scipy for independent checks."""
