"""The design atlas's surrogate: one Gaussian-process regression per quantity of a sweep.

The quantities of each design (from :func:`~inflatables.sweep.atlas_rows` and
:func:`~inflatables.sweep.outcome_rows`):

- ``k0_over_t``: k0 / t (N/mm^2), regressed on its logarithm (it spans decades and is
  positive), so its standard deviation is relative;
- ``k_over_k0@P`` and ``R_over_R0@P`` at each sweep pressure P (kPa), on the designs that
  hold P;
- ``p_max``: the highest sweep pressure held (kPa), on every design with a result.

Each is a scikit-learn ``GaussianProcessRegressor`` on the ratios scaled to the unit cube
of the sweep's bounds, with a constant x anisotropic Matern (nu = 5/2) kernel plus white
noise (the meshes' discretisation scatter), hyperparameters by maximum likelihood. Its
predictive standard deviation is the surrogate's own error bar; :meth:`Surrogate.cross_
validate` measures the real one (k-fold, per quantity). Saved as JSON with its training
data, the fitted kernel's hyperparameters, the sweep's definition (material, protocol,
bounds) and the package version; loading refits with the saved hyperparameters (no
optimisation), which reproduces the predictions exactly.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from sklearn.exceptions import ConvergenceWarning

from . import __version__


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


def design_quantities(atlas: dict, outcomes: dict, names: tuple[str, ...]) -> dict:
    """Per design with a result: its ratios (n, d) and each quantity's values (NaN where
    the design does not hold that pressure)."""
    designs = [d for d, o in zip(outcomes["design"], outcomes["outcome"], strict=True)
               if o in ("ok", "limit")]  # fmt: skip
    index = {d: i for i, d in enumerate(designs)}
    pressures = sorted(set(float(p) for p in atlas["pressure_kPa"]))
    x = np.full((len(designs), len(names)), np.nan)
    values = {"k0_over_t": np.full(len(designs), np.nan), "p_max": np.full(len(designs), 0.0)}
    for p in pressures[1:]:
        values[f"k_over_k0@{p:g}"] = np.full(len(designs), np.nan)
        values[f"R_over_R0@{p:g}"] = np.full(len(designs), np.nan)
    for row in range(len(atlas["design"])):
        i = index[atlas["design"][row]]
        x[i] = [atlas[n][row] for n in names]
        p = float(atlas["pressure_kPa"][row])
        values["k0_over_t"][i] = atlas["k0_over_t_N_per_mm2"][row]
        values["p_max"][i] = max(values["p_max"][i], p)
        if p > 0:
            values[f"k_over_k0@{p:g}"][i] = atlas["k_over_k0"][row]
            values[f"R_over_R0@{p:g}"][i] = atlas["R_over_R0"][row]
    return {"designs": designs, "x": x, "values": values}


@dataclass
class Surrogate:
    """One GP per quantity on the unit cube of ``bounds`` (name -> (low, high))."""

    bounds: dict[str, tuple[float, float]]
    x: np.ndarray  # (n, d) ratios of the training designs
    values: dict[str, np.ndarray]  # quantity -> (n,) (NaN: not held)
    info: dict = field(default_factory=dict)  # the sweep's definition, version, ...
    thetas: dict[str, list[float]] = field(default_factory=dict)
    _models: dict = field(default_factory=dict, repr=False)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.bounds)

    @property
    def quantities(self) -> tuple[str, ...]:
        return tuple(self.values)

    def unit(self, x: np.ndarray) -> np.ndarray:
        low = np.array([self.bounds[n][0] for n in self.names])
        span = np.array([self.bounds[n][1] - self.bounds[n][0] for n in self.names])
        return (np.atleast_2d(x) - low) / np.where(span > 0, span, 1.0)

    @staticmethod
    def _target(quantity: str, y: np.ndarray) -> np.ndarray:
        return np.log(y) if quantity == "k0_over_t" else y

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
            model = self._train(q)
            if model is not None:
                self._models[q] = model
                self.thetas[q] = model.kernel_.theta.tolist()
        return self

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
        """Mean and standard deviation of ``quantity`` at ratios ``x`` (m, d). For
        ``k0_over_t`` both in N/mm^2 (the mean of the log-normal's median, its std the
        median times the log's std, to first order)."""
        mean, std = self._model(quantity).predict(self.unit(x), return_std=True)
        if quantity == "k0_over_t":
            median = np.exp(mean)
            return median, median * std
        return mean, std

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
                test = np.zeros(n, dtype=bool)
                test[order[k::folds]] = True
                test &= np.isfinite(y)
                model = self._train(q, rows=~test)
                if model is None or not test.any():
                    continue
                mean, std = model.predict(self.unit(self.x[test]), return_std=True)
                # k0/t: a relative error, against the log's std (relative, to first order)
                err = np.exp(mean) / y[test] - 1.0 if q == "k0_over_t" else mean - y[test]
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
            "format": "inflatables-surrogate-1",
            "version": __version__,
            "bounds": self.bounds,
            "x": self.x.tolist(),
            "values": {q: [None if not np.isfinite(v) else float(v) for v in y]
                       for q, y in self.values.items()},  # fmt: skip
            "thetas": self.thetas,
            "info": self.info,
        }
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> Surrogate:
        try:
            data = json.loads(Path(path).read_text())
            if data.get("format") != "inflatables-surrogate-1":
                raise ValueError("not an inflatables surrogate file")
            values = {q: np.array([np.nan if v is None else v for v in y], dtype=float)
                      for q, y in data["values"].items()}  # fmt: skip
            return cls({k: tuple(v) for k, v in data["bounds"].items()},
                       np.array(data["x"], dtype=float), values, data.get("info", {}),
                       data.get("thetas", {}))  # fmt: skip
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path}: cannot read the surrogate ({exc})") from None
