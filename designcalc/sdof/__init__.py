"""The single-inertia rig (Krak 2016, Section 6): its model and equation of motion (:mod:`.model`),
the exact event-driven solver (:mod:`.closed_form`, :mod:`.exact`), the scipy reference solutions
(:mod:`.reference`), the step response and its result (:mod:`.response`, :mod:`.results`) and the
step-response metrics (:mod:`.metrics`)."""
