"""The design atlas's surrogate: one Gaussian-process regression per quantity of a sweep.

The quantities of each design (:func:`design_row`, from its full-model result):

- ``k0_over_t``: k0 / t (N/mm^2), regressed on its logarithm (it spans decades and is
  positive), so its standard deviation is relative;
- ``k_over_k0@P`` and ``R_over_R0@P`` at each sweep pressure P (kPa), on the designs that
  hold P;
- ``p_max``: the highest sweep pressure held (kPa), on every design with a result.

Each is a scikit-learn ``GaussianProcessRegressor`` on the ratios scaled to the unit cube
of the sweep's bounds, with a constant x anisotropic Matern (nu = 5/2) kernel plus white
noise (the meshes' discretisation scatter), hyperparameters by maximum likelihood.
Recipe 2 (the default since the type II atlas's cross-validation, issue 14): a type II
design's pillar enters as the fraction f = (Ra/t) / (R/t - 1) of the room it has (the
feasible designs fill the unit square of (R/t, f), not a triangle of (R/t, Ra/t)), and
k/k0 is regressed on its logarithm like k0/t (a relative error bar; 5-fold errors of the
type II atlas fell 10-28% for k/k0, 29% for k0/t). Recipe 1 (ratios as they are, k/k0
plain) is how files of format 1 were fitted, and loads as it was. Its
predictive standard deviation is the surrogate's own error bar; :meth:`Surrogate.cross_
validate` measures the real one (k-fold, per quantity). Saved as JSON with its training
data, the fitted kernel's hyperparameters, the sweep's definition (material, protocol,
bounds) and the package version; loading refits with the saved hyperparameters (no
optimisation), which reproduces the predictions exactly. :meth:`Surrogate.fit_cached`
keeps the fitted hyperparameters (and the k-fold errors) in a folder under a key of the
training data, so that refitting the same data, as a resumed adaptive sweep does for each
round it re-derives, reads them instead of optimising again, with the same predictions.

**Near the ballooning limit** the GPs' own error bars are too small: a design for which
P is the last sweep pressure it holds (its limit point lies within one step above P)
changes fastest there, and the shipped type II atlas's 5-fold residuals of k/k0 and R/R0
at those designs are 2-4x their predicted std (75-87% within 2 std, against 93-100%
elsewhere). :meth:`Surrogate.calibrate_near_limit` measures an extra std per quantity
from those out-of-fold residuals, and :meth:`Surrogate.predict` adds it in quadrature,
weighted by the probability that P is the design's last pressure (from the ``p_max``
surrogate): ``std^2 + P(last) * extra^2``. The mean is unchanged. The top sweep
pressure has no step above it to tell, and gets no extra. A file without the
calibration (format-2 files before it) predicts as it did.
"""

from __future__ import annotations

import hashlib
import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from .. import interrupts
from ..output.folder import write_atomically
from ..studies.result import CaseResult
from ..version import __version__

#: The surrogate recipe new fits use (module doc); format-1 files were fitted with 1.
RECIPE = 2
#: Quantities regressed on their logarithm, by recipe (mean: the median, std relative).
LOG_TARGETS = {1: ("k0_over_t",), 2: ("k0_over_t", "k_over_k0")}
#: The fewest designs expected at their last pressure (the sum of P(last) over the
#: k-fold's held-out designs) from which :meth:`Surrogate.calibrate_near_limit` measures.
NEAR_LIMIT_DESIGNS = 10
#: Bump when the regression changes (kernel, hyperparameter bounds, restarts, the
#: k-fold split): it keys :meth:`Surrogate.fit_cached`'s files with the training data.
FIT_VERSION = 1
#: The open range of each quantity's values a particle can have (:meth:`Surrogate.check`;
#: p_max: >= 0 kPa): wider by far than any design's, narrow enough to catch a corrupt file.
VALUE_RANGES = {"k0_over_t": (0.0, 1e3), "k_over_k0": (0.0, 100.0),
                "R_over_R0": (0.0, 10.0), "p_max": (0.0, math.inf)}  # fmt: skip


def _kernel(dim: int):
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel

    return (ConstantKernel(1.0, (1e-3, 1e3)) * Matern(np.full(dim, 0.5), (1e-2, 1e2), nu=2.5)
            + WhiteKernel(1e-4, (1e-10, 1e-1)))  # fmt: skip


def _regressor(dim: int, theta: np.ndarray | None = None, seed: int = 0):
    from sklearn.gaussian_process import GaussianProcessRegressor

    kernel = _kernel(dim)
    if theta is not None:
        kernel = kernel.clone_with_theta(np.asarray(theta, dtype=float))
    return GaussianProcessRegressor(
        kernel, normalize_y=True, optimizer=None if theta is not None else "fmin_l_bfgs_b",
        n_restarts_optimizer=0 if theta is not None else 2, random_state=seed,
    )  # fmt: skip


def design_row(result: CaseResult) -> dict[str, float]:
    """The atlas's quantities of one design from its full-model result (module doc):
    ``k0_over_t`` (N/mm^2), ``p_max`` (kPa), and ``k_over_k0@P``, ``R_over_R0@P`` at each
    pressure P > 0 it holds (P formatted ``{P:g}``, as the atlas's keys). The one place
    the row is built: the sweep's surrogate (:func:`design_quantities`) and a design's
    verification joining it (:func:`~inflatables.design.verify.with_design`)."""
    p, k, radius = result.pressures_kpa, result.stiffness, result.radius
    row = {"k0_over_t": float(k[0] / result.thickness), "p_max": max(0.0, float(p.max()))}
    for i in range(1, len(p)):
        row[f"k_over_k0@{float(p[i]):g}"] = float(k[i] / k[0])
        row[f"R_over_R0@{float(p[i]):g}"] = float(radius[i] / radius[0])
    return row


def design_quantities(points, results: Sequence[CaseResult | None],
                      names: tuple[str, ...]) -> dict:  # fmt: skip
    """Per design with a result (``ok`` or ``limit``): its ratios (n, d) and each
    quantity's values (NaN where the design does not hold that pressure), from
    :func:`design_row`; ``points`` are the sweep's design points."""
    held = [(p, r) for p, r in zip(points, results, strict=True)
            if r is not None and r.outcome in ("ok", "limit")]  # fmt: skip
    pressures = sorted({float(v) for _, r in held for v in r.pressures_kpa})
    keys = ["k0_over_t", "p_max"] + [f"{base}@{v:g}" for v in pressures[1:]
                                     for base in ("k_over_k0", "R_over_R0")]  # fmt: skip
    x = np.array([[p.ratios[n] for n in names] for p, _ in held], dtype=float).reshape(
        len(held), len(names))
    values = {q: np.full(len(held), np.nan) for q in keys}
    for i, (_, r) in enumerate(held):
        for q, v in design_row(r).items():
            values[q][i] = v
    return {"designs": [p.index for p, _ in held], "x": x, "values": values}


@dataclass
class Surrogate:
    """One GP per quantity on the unit cube of ``bounds`` (name -> (low, high))."""

    bounds: dict[str, tuple[float, float]]
    x: np.ndarray  # (n, d) ratios of the training designs
    values: dict[str, np.ndarray]  # quantity -> (n,) (NaN: not held)
    info: dict = field(default_factory=dict)  # the sweep's definition, version, ...
    thetas: dict[str, list[float]] = field(default_factory=dict)
    recipe: int = RECIPE
    #: k-fold errors (:meth:`cross_validate`'s) when :meth:`fit_cached` was asked for them
    errors: dict = field(default_factory=dict, repr=False)
    #: quantity -> extra std (its units) of a design at its last pressure held
    #: (:meth:`calibrate_near_limit`; module doc); empty: none
    near_limit: dict[str, float] = field(default_factory=dict)
    #: quantity -> the smallest std :meth:`predict` gives (its units; k0_over_t relative):
    #: an atlas's own k-fold RMS error (:func:`~inflatables.design.load_atlas` sets it),
    #: so that no band is narrower than the error the atlas was measured to make
    error_floor: dict[str, float] = field(default_factory=dict)
    _models: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.recipe not in LOG_TARGETS:
            raise ValueError(f"surrogate recipe {self.recipe!r}: allowed "
                             f"{', '.join(map(str, LOG_TARGETS))}")  # fmt: skip
        self.check()

    def check(self) -> None:
        """ValueError naming what is wrong unless the training data make a surrogate:
        x (n, d) finite, one value per design of each quantity, every value finite and in
        its quantity's range (:data:`VALUE_RANGES`; NaN only where a design does not hold
        a pressure), bounds finite with low <= high."""
        x = np.asarray(self.x, dtype=float)
        d = len(self.bounds)
        if x.ndim != 2 or x.shape[1] != d:
            raise ValueError(f"the designs' ratios have shape {x.shape}, not (n, {d}) for "
                             f"the bounds of {', '.join(self.bounds)}")  # fmt: skip
        if not np.all(np.isfinite(x)):
            row = int(np.flatnonzero(~np.all(np.isfinite(x), axis=1))[0])
            raise ValueError(f"design {row}: its ratios are not finite numbers")
        for name, (lo, hi) in self.bounds.items():
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"bounds of {name}: {lo!r}:{hi!r}, need finite low <= high")
        for q, y in self.values.items():
            y = np.asarray(y, dtype=float)
            if y.shape != (len(x),):
                raise ValueError(f"{q}: {y.size} values for {len(x)} designs (out of step)")
            base = q.split("@")[0]
            lo, hi = VALUE_RANGES.get(base, (-math.inf, math.inf))
            finite = np.isfinite(y)
            if base in ("k0_over_t", "p_max") and not finite.all():
                row = int(np.flatnonzero(~finite)[0])
                raise ValueError(f"{q}: design {row} has no value ({y[row]:g}); every "
                                 "design with a result has one")  # fmt: skip
            bad = finite & ~((y > lo) & (y < hi)) if base != "p_max" else finite & (y < 0)
            if bad.any() or np.isinf(y).any():
                row = int(np.flatnonzero(bad | np.isinf(y))[0])
                raise ValueError(f"{q}: design {row} has {y[row]:g}, outside the range "
                                 f"{lo:g} < {base} < {hi:g} a particle can have")  # fmt: skip

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.bounds)

    @property
    def quantities(self) -> tuple[str, ...]:
        return tuple(self.values)

    @property
    def pressures(self) -> list[float]:
        """The sweep's pressures above 0 (kPa), ascending: those of the ``Q@P`` quantities."""
        return sorted({float(q.split("@")[1]) for q in self.quantities if "@" in q})

    @property
    def step(self) -> float:
        """The sweep's pressure step (kPa): the smallest gap between its pressures, from 0
        (1 without pressures)."""
        return float(min(np.diff([0.0, *self.pressures]), default=1.0))

    def unit(self, x: np.ndarray) -> np.ndarray:
        """The regression's inputs (m, d) of ratios ``x``: each ratio scaled to the unit
        interval of its bounds; with recipe 2 a type II design's Ra/t replaced by the
        fraction (Ra/t) / (R/t - 1) (its bounds 0 to 1)."""
        low = np.array([self.bounds[n][0] for n in self.names])
        span = np.array([self.bounds[n][1] - self.bounds[n][0] for n in self.names])
        x = np.atleast_2d(np.asarray(x, dtype=float))
        out = (x - low) / np.where(span > 0, span, 1.0)
        if self.recipe >= 2 and {"Ra_over_t", "R_over_t"} <= set(self.names):
            a, r = self.names.index("Ra_over_t"), self.names.index("R_over_t")
            out[:, a] = x[:, a] / np.maximum(x[:, r] - 1.0, 1e-12)
        return out

    def _logarithmic(self, quantity: str) -> bool:
        return quantity.split("@")[0] in LOG_TARGETS[self.recipe]

    def _target(self, quantity: str, y: np.ndarray) -> np.ndarray:
        return np.log(y) if self._logarithmic(quantity) else y

    def _back(self, quantity: str, mean: np.ndarray, std: np.ndarray):
        """The regression's mean and std back in the quantity's units (a log-normal's
        median, and the median times the log's std, to first order)."""
        if self._logarithmic(quantity):
            median = np.exp(mean)
            return median, median * std
        return mean, std

    def _train(self, quantity: str, rows: np.ndarray | None = None, theta=None):
        y = self.values[quantity]
        use = np.isfinite(y) if rows is None else rows & np.isfinite(y)
        if use.sum() < 2:
            return None
        model = _regressor(len(self.names), theta)
        with warnings.catch_warnings():
            # L-BFGS-B ends "ABNORMAL" where the likelihood is flat at a bound (the noise
            # of data without scatter at its floor): the fit is still its best point
            warnings.simplefilter("ignore", category=ConvergenceWarning)
            model.fit(self.unit(self.x[use]), self._target(quantity, y[use]))
        return model

    def fit(self) -> Surrogate:
        """Fit every quantity (maximum likelihood), keeping the hyperparameters."""
        for q in self.quantities:
            interrupts.check()  # Ctrl-C or SIGTERM: a fit takes seconds a quantity
            model = self._train(q)
            if model is not None:
                self._models[q] = model
                self.thetas[q] = model.kernel_.theta.tolist()
        return self

    def fingerprint(self) -> str:
        """A key of everything a fit depends on: the training data (ratios and values, in
        order), the bounds (in order), the recipe, :data:`FIT_VERSION` and scikit-learn's
        version."""
        import sklearn

        digest = hashlib.sha256(json.dumps(
            [FIT_VERSION, self.recipe, sklearn.__version__, list(self.bounds.items()),
             list(self.values)]).encode())  # fmt: skip
        digest.update(np.ascontiguousarray(self.x, dtype=float).tobytes())
        for y in self.values.values():
            digest.update(np.ascontiguousarray(y, dtype=float).tobytes())
        return digest.hexdigest()[:24]

    def fit_cached(self, folder: Path, folds: int | None = None) -> Surrogate:
        """:meth:`fit`, or the hyperparameters a fit of the same data left in ``folder``
        (``FINGERPRINT.json``, :meth:`fingerprint`): the same predictions to the bit,
        without optimising. With ``folds`` the k-fold errors (:meth:`cross_validate`,
        seed 0) are kept there too and set as :attr:`errors`, and the near-limit
        calibration (:meth:`calibrate_near_limit`, the same folds) as :attr:`near_limit`.
        An unreadable file is fitted again and replaced."""
        path = Path(folder) / f"{self.fingerprint()}.json"
        stored: dict = {}
        try:
            stored = json.loads(path.read_text())
            thetas = {q: [float(v) for v in t] for q, t in stored["thetas"].items()}
            kept = stored.get("cross_validation", {})
            if not (isinstance(kept, dict) and set(thetas) <= set(self.values)):
                raise ValueError("another fit")
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            thetas, kept = None, {}
        write = thetas is None
        if thetas is None:
            self.fit()
        else:
            self.thetas, self._models = thetas, {}
        self.errors = {}
        near = stored.get("near_limit", {}) if not write else {}
        near = near if isinstance(near, dict) else {}
        if folds:
            if str(folds) not in kept:
                kept, write = {**kept, str(folds): self.cross_validate(folds)}, True
            self.errors = kept[str(folds)]
            if not isinstance(near.get(str(folds)), dict):
                near, write = {**near, str(folds): self.calibrate_near_limit(folds)}, True
            self.near_limit = {q: float(v) for q, v in near[str(folds)].items()}
        if write:
            record = {"format": "inflatables-surrogate-fit-1", "thetas": self.thetas,
                      "cross_validation": kept, "near_limit": near}  # fmt: skip
            Path(folder).mkdir(parents=True, exist_ok=True)
            write_atomically(path, json.dumps(record))
        return self

    def refitted(self, recipe: int = RECIPE) -> Surrogate:
        """The same training data fitted afresh with ``recipe`` (maximum likelihood): an
        atlas made under an older recipe brought up to date without simulating again."""
        return Surrogate(dict(self.bounds), self.x.copy(), {q: v.copy() for q, v in
                         self.values.items()}, dict(self.info), recipe=recipe).fit()  # fmt: skip

    def _model(self, quantity: str):
        if quantity not in self._models:
            if quantity not in self.values:
                raise KeyError(f"quantity {quantity!r}: the atlas has "
                               f"{', '.join(self.quantities)}")  # fmt: skip
            model = self._train(quantity, theta=self.thetas.get(quantity))
            if model is None:
                raise ValueError(f"quantity {quantity!r}: fewer than 2 designs hold it")
            self._models[quantity] = model
        return self._models[quantity]

    def predict(self, quantity: str, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean and standard deviation of ``quantity`` at ratios ``x`` (m, d), in its
        units (k0_over_t N/mm^2). For a quantity regressed on its logarithm the mean is
        the log-normal's median and the std the median times the log's std; with a
        near-limit calibration (module doc) its extra std is added in quadrature,
        weighted by the probability that the quantity's pressure is the design's last;
        with an :attr:`error_floor` the std is at least that."""
        mean, std = self._back(quantity, *self._model(quantity).predict(self.unit(x),
                                                                          return_std=True))
        extra = self.near_limit.get(quantity, 0.0)
        if extra > 0:
            last = self.last_probability(float(quantity.split("@")[1]), x)
            std = np.sqrt(std**2 + last * extra**2)
        floor = self.error_floor.get(quantity, 0.0)
        if floor > 0:  # never narrower than the atlas's measured error
            std = np.maximum(std, floor * np.abs(mean) if quantity == "k0_over_t" else floor)
        return mean, std

    def last_probability(self, pressure: float, x: np.ndarray, model=None) -> np.ndarray:
        """The probability (m,) that ``pressure`` (kPa, a sweep pressure) is the highest
        one designs ``x`` hold, from the ``p_max`` surrogate (a step function of the
        sweep's pressures: half a step either side); zeros without one."""
        from scipy.special import ndtr

        if model is None:
            try:
                model = self._model("p_max")
            except (KeyError, ValueError):
                return np.zeros(len(np.atleast_2d(x)))
        mean, std = model.predict(self.unit(x), return_std=True)
        half, std = 0.5 * self.step, np.maximum(std, 1e-12)
        return ndtr((mean - pressure + half) / std) - ndtr((mean - pressure - half) / std)

    def calibrate_near_limit(self, folds: int = 5, seed: int = 0) -> dict[str, float]:
        """The extra std (module doc) of each k/k0 and R/R0 below the top sweep pressure,
        from out-of-fold residuals (``folds``-fold, the fitted hyperparameters kept): the
        e >= 0 that fits err^2 = std^2 + P(last) e^2 best in least squares over the
        held-out designs (a method of moments), P(last) from each fold's own ``p_max``
        fit. Sets and returns :attr:`near_limit`."""
        self.near_limit = {}
        if not self.pressures or "p_max" not in self.thetas:
            return self.near_limit
        n, top = len(self.x), max(self.pressures)
        order = np.random.default_rng(seed).permutation(n)
        tests = []
        for k in range(min(folds, n)):
            test = np.zeros(n, dtype=bool)
            test[order[k::folds]] = True
            tests.append((test, self._train("p_max", rows=~test, theta=self.thetas["p_max"])))
        for q in self.quantities:
            p = float(q.split("@")[1]) if "@" in q else top
            if p >= top or q not in self.thetas:
                continue
            y = self.values[q]
            err2, var, last = [], [], []
            for test, pmax in tests:
                interrupts.check()
                test = test & np.isfinite(y)
                model = self._train(q, rows=~test, theta=self.thetas[q])
                if model is None or pmax is None or not test.any():
                    continue
                mean, std = self._back(q, *model.predict(self.unit(self.x[test]),
                                                         return_std=True))  # fmt: skip
                err2.extend(((mean - y[test]) ** 2).tolist())
                var.extend((std**2).tolist())
                last.extend(self.last_probability(p, self.x[test], pmax).tolist())
            e2, v, w = (np.array(a) for a in (err2, var, last))
            # E[err^2] = std^2 + P(last) extra^2: least squares in extra^2 (moments),
            # which weighs the designs likely at their last pressure; only where the
            # designs expected at their last pressure are enough to measure it
            if float(np.sum(w)) >= NEAR_LIMIT_DESIGNS:
                extra2 = float(np.sum(w * (e2 - v)) / np.sum(w * w))
                if extra2 > 0:
                    self.near_limit[q] = math.sqrt(extra2)
        return self.near_limit

    def cross_validate(self, folds: int = 5, seed: int = 0) -> dict[str, dict[str, float]]:
        """k-fold errors per quantity, with the hyperparameters refitted on each fold's
        training part: RMS error (relative for k0/t), and the fraction of held-out
        designs within 2 predicted standard deviations."""
        n = len(self.x)
        order = np.random.default_rng(seed).permutation(n)
        out = {}
        for q in self.quantities:
            y = self.values[q]
            errors, inside = [], []
            for k in range(min(folds, n)):
                interrupts.check()
                test = np.zeros(n, dtype=bool)
                test[order[k::folds]] = True
                test &= np.isfinite(y)
                model = self._train(q, rows=~test)
                if model is None or not test.any():
                    continue
                mean, std = self._back(q, *model.predict(self.unit(self.x[test]),
                                                         return_std=True))  # fmt: skip
                # k0/t: a relative error against a relative std; the others absolute
                if q == "k0_over_t":
                    err, std = mean / y[test] - 1.0, std / mean
                else:
                    err = mean - y[test]
                errors.extend(err.tolist())
                inside.extend((np.abs(err) <= 2 * np.maximum(std, 1e-300)).tolist())
            if errors:
                out[q] = {"rms": float(math.sqrt(np.mean(np.square(errors)))),
                          "max": float(np.max(np.abs(errors))),
                          "within_2_std": float(np.mean(inside)),
                          "designs": len(errors)}  # fmt: skip
        return out

    # -- files ----------------------------------------------------------------------------
    def save(self, path: Path) -> None:
        data = {
            "format": "inflatables-surrogate-2",
            "recipe": self.recipe,
            "version": __version__,
            "bounds": self.bounds,
            "x": self.x.tolist(),
            "values": {q: [None if not np.isfinite(v) else float(v) for v in y]
                       for q, y in self.values.items()},  # fmt: skip
            "thetas": self.thetas,
            "near_limit": self.near_limit,
            "info": self.info,
        }
        write_atomically(path, json.dumps(data, indent=1))

    @classmethod
    def load(cls, path: Path) -> Surrogate:
        try:
            data = json.loads(Path(path).read_text())
            form = data.get("format")
            if form not in ("inflatables-surrogate-1", "inflatables-surrogate-2"):
                raise ValueError("not an inflatables surrogate file")
            recipe = 1 if form.endswith("-1") else int(data["recipe"])
            values = {q: np.array([np.nan if v is None else v for v in y], dtype=float)
                      for q, y in data["values"].items()}  # fmt: skip
            return cls({k: tuple(v) for k, v in data["bounds"].items()},
                       np.array(data["x"], dtype=float), values, data.get("info", {}),
                       data.get("thetas", {}), recipe,
                       near_limit={q: float(v) for q, v in
                                   data.get("near_limit", {}).items()})  # fmt: skip
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path}: cannot read the surrogate ({exc})") from None
