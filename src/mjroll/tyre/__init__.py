"""Tyre rolling-loss models behind one interface.

>>> from mjroll.tyre import get_model, MODEL_NAMES
>>> model = get_model("ebm")
>>> res = model.evaluate(fz_N, speed_mps, slip_angle_rad, camber_rad)   # arrays broadcast
>>> frr_N, fy_N, mz_Nm, loss_W = model.fast()(5000.0, 20.0, 0.0, 0.0)   # plain floats

Models: ``ebm`` (extended brush model, :mod:`mjroll.tyre.ebm`), ``constant`` (ISO 28580
single coefficient), ``j2452`` (SAE J2452 speed/load law), ``mf61`` (Magic Formula 6.1
rolling resistance moment from a TYDEX ``.tir`` file).
"""

from __future__ import annotations

import importlib

from mjroll.errors import InputError
from mjroll.tyre.base import (
    ISO_LOAD_N,
    ISO_PRESSURE_PA,
    ISO_SPEED_MPS,
    STATIC_LOAD_FRONT_N,
    STATIC_LOAD_REAR_N,
    UNLOADED_RADIUS_M,
    TyreModel,
    TyreResult,
)

MODEL_NAMES = ("ebm", "constant", "j2452", "mf61")

_CLASSES = {
    "ebm": ("mjroll.tyre.ebm", "EBMModel"),
    "constant": ("mjroll.tyre.constant", "ConstantModel"),
    "j2452": ("mjroll.tyre.j2452", "J2452Model"),
    "mf61": ("mjroll.tyre.mf61", "MF61Model"),
}


def get_model(name: str = "ebm", **params) -> TyreModel:
    """Return the tyre model ``name`` (case-insensitive), built with keyword ``params``
    (for ``mf61``: ``tir_path=...``)."""
    key = str(name).strip().lower()
    if key not in _CLASSES:
        raise InputError(f"unknown tyre model {name!r} (choose from {', '.join(MODEL_NAMES)})",
                         source="model")
    module, cls = _CLASSES[key]
    try:
        klass = getattr(importlib.import_module(module), cls)
    except (ImportError, AttributeError) as exc:  # a model not yet available in this tree
        raise InputError(f"tyre model {key!r} is not available ({exc})", source="model") from None
    try:
        return klass(**params)
    except TypeError as exc:
        raise InputError(f"bad parameter for tyre model {key!r}: {exc}", source="model") from None


__all__ = [
    "ISO_LOAD_N", "ISO_PRESSURE_PA", "ISO_SPEED_MPS", "MODEL_NAMES", "STATIC_LOAD_FRONT_N",
    "STATIC_LOAD_REAR_N", "UNLOADED_RADIUS_M", "TyreModel", "TyreResult", "get_model",
]
