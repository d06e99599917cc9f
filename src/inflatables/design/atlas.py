"""The atlases: the one shipped per particle type (``design/atlases/I``, ``II``) or a
folder ``inflatables sweep`` wrote, loaded as its surrogate (:func:`load_atlas`) with its
bands no narrower than its own cross-validated error, the warning for an atlas too small
to trust, and the model it was made with (the verification's).
"""

from __future__ import annotations

import math
from pathlib import Path

from .space import RATIOS
from .surrogate import Surrogate
from .targets import DesignError


def shipped_atlas(kind: str) -> Path:
    """The folder of the atlas shipped with the package for particle type ``kind``."""
    from importlib.resources import files

    if kind not in RATIOS:
        raise DesignError(f"particle {kind!r}: allowed I or II")
    return Path(str(files("inflatables.design") / "atlases" / kind))


def load_atlas(kind: str, folder: Path | None = None) -> Surrogate:
    """The surrogate of an atlas folder (``inflatables sweep``'s output; default: the
    shipped one), checked to be of particle type ``kind``."""
    folder = shipped_atlas(kind) if folder is None else Path(folder)
    path = folder / "surrogate.json"
    if not path.is_file():
        raise DesignError(f"atlas {folder}: no surrogate.json (make one with "
                          f"`inflatables sweep --particle {kind} --out {folder}`)")  # fmt: skip
    try:
        surrogate = Surrogate.load(path)
    except ValueError as exc:
        raise DesignError(f"atlas {folder}: {exc}") from None
    found = surrogate.info.get("particle")
    if found != kind:
        raise DesignError(f"atlas {folder}: made for type {found} particles, not type {kind}")
    surrogate.error_floor = _cross_validated_error(folder, surrogate)
    return surrogate


#: An atlas of fewer designs than this is too small to trust (:func:`atlas_warning`); the
#: shipped ones hold 384 (type I) and 468 (type II).
MIN_ATLAS_DESIGNS = 32


def _cross_validated_error(folder: Path, surrogate: Surrogate) -> dict[str, float]:
    """The atlas's k-fold RMS error per quantity: its ``cross_validation.csv`` (written
    by ``inflatables sweep``), or measured now for an atlas without one (5-fold; seconds
    for an atlas small enough to need it, skipped above 128 designs)."""
    import csv

    path = folder / "cross_validation.csv"
    if path.is_file():
        try:
            with open(path, newline="") as fh:
                rows = list(csv.DictReader(fh))
            out = {r["quantity"]: float(r["rms"]) for r in rows}
        except (OSError, KeyError, TypeError, ValueError):
            raise DesignError(f"atlas {folder}: cross_validation.csv is not readable") from None
        if not all(math.isfinite(v) and v >= 0 for v in out.values()):
            raise DesignError(f"atlas {folder}: cross_validation.csv holds an RMS error that "
                              "is not a finite number >= 0")  # fmt: skip
        return out
    if len(surrogate.x) > 128:
        return {}
    return {q: e["rms"] for q, e in surrogate.cross_validate(5).items()}


def atlas_warning(surrogate: Surrogate, folder: Path | None = None) -> str | None:
    """A warning for an atlas too small to trust (fewer than :data:`MIN_ATLAS_DESIGNS`
    designs), naming its largest cross-validated error of k/k0; None otherwise."""
    n = len(surrogate.x)
    if n >= MIN_ATLAS_DESIGNS:
        return None
    where = f"atlas {folder}" if folder is not None else "the atlas"
    ratios = {q: e for q, e in surrogate.error_floor.items() if q.startswith("k_over_k0@")}
    worst = max(ratios.items(), key=lambda item: item[1], default=None)
    said = (f"; its cross-validated RMS error of {worst[0]} kPa is {worst[1]:.3g}, and "
            "every band is widened to at least that error" if worst else "")
    return (f"{where} holds only {n} designs, too few to trust (at least "
            f"{MIN_ATLAS_DESIGNS}; the shipped atlases hold 384 and 468){said}; sweep more "
            "designs (inflatables sweep --n)")


def atlas_model(surrogate: Surrogate):
    """The particle model the atlas was made with (the verification's model)."""
    import json

    from ..models.continuum import ContinuumModel

    model = ContinuumModel()
    described = json.loads(json.dumps(model.describe(), default=str))
    if surrogate.info.get("model") != described:
        raise DesignError("the atlas was made with a model other than the default continuum "
                          "reading; verification needs the same model (sweep again with "
                          "this version)")  # fmt: skip
    return model
