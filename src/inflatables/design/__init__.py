"""Design: which particle to build for a k(p) and R(p). The design space and its samples
(:mod:`.space`), sweeps of it on Dask (:mod:`.sweep`), the atlas's surrogate
(:mod:`.surrogate`) and its adaptive sampling (:mod:`.adaptive`), the shipped atlases
(:mod:`.atlas`), targets (:mod:`.targets`), the design question (:mod:`.problem`), its
search (:mod:`.search`), verification with the full model (:mod:`.verify`), and the
maps (:mod:`.maps`) and report (:mod:`.report`).

The names of the 0.6 module ``inflatables.design`` are read here from where they went
(``from inflatables.design import load_atlas`` still works).
"""

import importlib

#: name -> the module of this package that defines it
_NAMES = {
    "DesignError": "targets", "DesignTarget": "targets", "QUANTITIES": "targets",
    "merge_targets": "targets", "parse_target": "targets", "Target": "targets",
    "Candidate": "problem", "MouldLimits": "problem", "Fabrication": "problem",
    "LENGTHS": "problem", "Problem": "problem", "T_REF": "problem", "parse_fixes": "problem",
    "scaled_protocol": "problem", "search": "search", "atlas_model": "atlas",
    "atlas_warning": "atlas", "load_atlas": "atlas", "shipped_atlas": "atlas",
    "DesignResult": "verify", "design": "verify", "predicted_meets": "verify",
    "verification_case": "verify", "verified_values": "verify", "with_design": "verify",
}  # fmt: skip


def __getattr__(name: str):
    module = _NAMES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
