"""designcalc: transient torsional dynamics of vehicle clutch dampers and drivelines.

The package is layered (imports point down):

* numerical core: :mod:`designcalc.damper`, :mod:`designcalc.excitation`,
  :mod:`designcalc.sdof`, :mod:`designcalc.solvers`, :mod:`designcalc.metrics`
  (never open files, print or plot);
* results: :mod:`designcalc.results`;
* edges: :mod:`designcalc.units` and :mod:`designcalc.casefile` (unit conversion and case files),
  :mod:`designcalc.io` (atomic output), :mod:`designcalc.cli` (command line).

Everything inside is SI: angles in rad, torques in N·m, inertias in kg·m², times in s.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("designcalc")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0+src"

__all__ = ["__version__"]
