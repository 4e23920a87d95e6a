"""mjroll: tyre rolling losses over driving cycles, from a half-car and a MuJoCo multibody car.

The physics modules (``cycles``, ``tyre``, ``halfcar``, ``multibody``, ``energy``) are plain
Python and know nothing of the command line (``mjroll.cli``).
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("mjroll")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
