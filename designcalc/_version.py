"""The installed version of designcalc (``0.1.0+src`` when run from a source tree that is not
installed)."""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("designcalc")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0+src"
