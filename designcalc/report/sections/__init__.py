"""The sections of a report, one module each (listed in :data:`designcalc.report.registry.SECTIONS`):
``inputs`` (title block and inputs of any case), ``damper``, ``step`` (model and step response),
``sizing``, ``modal``, ``runup`` and ``diagnosis``."""
