"""Studies: named sets of cases with their tables, figures and report, in one registry
(:mod:`inflatables.studies.registry`), run through the cache (:mod:`inflatables.studies.
runner`).

Every other module (or package) of this folder is a study: it is imported when the
package is, and registers itself with :func:`~inflatables.studies.registry.register`. A
new study (the paper's, a design sweep) is one new file here.
"""

import importlib
import pkgutil

from .registry import (
    STUDIES,
    Study,
    StudyReport,
    StudyRun,
    add_radius_ratio,
    case_rows,
    register,
    result_rows,
    summary_text,
    write_summary,
)

__all__ = ["STUDIES", "Study", "StudyReport", "StudyRun", "add_radius_ratio", "case_rows",
           "register", "result_rows", "summary_text", "write_summary"]  # fmt: skip

#: the modules of this folder that are not studies
NOT_STUDIES = ("paper", "paper_figures", "registry", "result", "runner")

for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _module.name not in NOT_STUDIES:
        importlib.import_module(f"{__name__}.{_module.name}")
