"""Rigid flat plates with Coulomb friction (the paper's ABAQUS contact, mu = 0.15).

The plates are the planes x = ``right`` and x = ``left`` (``left = None`` for a model
cut by the symmetry plane x = 0, where the left plate is the mirror image). Contact is
enforced at the quadrature points of the outer surface (6 per face, reference areas as
weights): a point past a plate by d > 0 stores (k_n / 2) d^2 per unit area, a penalty
whose stiffness k_n (MPa/mm) is a documented parameter, shown converged in the tests.

Friction is elastic-plastic (Coulomb with a tangential penalty k_t), history-dependent
over the load steps, not a viscosity:

- each contact point has an anchor, the tangential (y, z) position it sticks to;
- within a step, a point that was in contact at the lagged state stores
  psi(s) = k_t |s|^2 / 2 while k_t |s| <= tau_c, else tau_c |s| - tau_c^2 / (2 k_t), with
  s its tangential offset from the anchor and tau_c = mu p_n the slip limit from the
  lagged normal pressure p_n; psi is convex, so each step is still a minimisation;
- :meth:`relagged` takes p_n and the active set from a state: the Newton run of a step
  takes them at each iterate, with :meth:`lag_coupling` the part of the tangent the
  lagged energy leaves out (:mod:`inflatables.solvers.lagging`; fixed-point passes are
  the fallback); :meth:`committed` ends the step: sticking points keep their anchors,
  slipping ones drag them to the slip surface, free ones reset.

``mu = 0`` is frictionless and ``mu = inf`` sticks fully. Lengths mm, pressures MPa,
energies N*mm, forces N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numba
import numpy as np

from ..core.elements import triangle_rule, triangle_shape
from ..core.hessian import BlockHessian
from ..core.mesh import Mesh


@dataclass(frozen=True, eq=False)
class FlatPlates:
    n_nodes: int
    faces: np.ndarray  # (F, n) outer faces
    shape: np.ndarray  # (Q, n) shape functions at the face quadrature points
    weights: np.ndarray  # (F, Q) reference areas, mm^2
    normal_stiffness: float  # k_n, MPa/mm
    tangential_stiffness: float  # k_t, MPa/mm
    mu: float
    right: float = np.inf
    left: float | None = -np.inf
    anchors: np.ndarray | None = None  # (F, Q, 2)
    lag_pressure: np.ndarray | None = None  # (F, Q) lagged normal pressure, MPa

    #: Smooth in the closure: a closure step may start from a linear predictor.
    smooth = True
    #: The lagged normal pressure may follow the Newton iterate (:meth:`lag_coupling`).
    lag_follows = True

    @property
    def lagged(self) -> bool:
        """Whether the energy depends on the lagged normal pressure (friction is on)."""
        return self.mu > 0

    def summary(self) -> dict:
        return {"contact_stiffness_MPa_per_mm": self.normal_stiffness, "friction": self.mu}

    def summary_line(self) -> str:
        return f"flat plates (k_n = {self.normal_stiffness:.4g} MPa/mm, friction {self.mu:g})"

    # -- state changes ---------------------------------------------------------------------
    def moved(self, left: float | None, right: float) -> FlatPlates:
        if self.left is not None and left is None:
            raise ValueError("the left plate is simulated: give its position")
        return replace(self, left=None if left is None else float(left), right=float(right))

    def _history(self) -> tuple[np.ndarray, np.ndarray]:
        """The anchors (F, Q, 2) and the lagged pressure (F, Q) of the current step."""
        if self.anchors is None or self.lag_pressure is None:
            raise RuntimeError("flat plates: call with_anchors(x) before a compression step")
        return self.anchors, self.lag_pressure

    def points(self, x: np.ndarray) -> np.ndarray:
        """Positions (F, Q, 3) of the contact quadrature points."""
        return face_points(self.shape, self.faces, np.ascontiguousarray(x, dtype=float))

    def _penetration(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """d (F, Q) >= 0 past the plate and the outward normal sign (+1 right, -1 left)."""
        d_right = p[..., 0] - self.right
        if self.left is None:
            return np.maximum(d_right, 0.0), np.ones(d_right.shape)
        d_left = self.left - p[..., 0]
        right = d_right >= d_left
        return np.maximum(np.where(right, d_right, d_left), 0.0), np.where(right, 1.0, -1.0)

    def with_anchors(self, x: np.ndarray) -> FlatPlates:
        """Anchors at the current tangential positions, nothing lagged (a fresh start)."""
        p = self.points(x)
        return replace(self, anchors=p[..., 1:].copy(), lag_pressure=np.zeros(p.shape[:2]))

    def relagged(self, x: np.ndarray, weight: float = 1.0) -> FlatPlates:
        """The same step with the normal pressure and active set taken from ``x``.

        ``weight < 1`` under-relaxes: the new lagged pressure is ``weight`` times the one
        ``x`` implies plus ``1 - weight`` times the old. This ends the two-cycle of a point
        on the edge of the contact that sticks (and is pushed out of contact) when it
        is lagged active, and slides back in when it is not: relaxed, it stays active
        with a pressure that shrinks geometrically to its equilibrium value.
        """
        d, _ = self._penetration(self.points(x))
        new = self.normal_stiffness * d
        if weight != 1.0:
            new = weight * new + (1.0 - weight) * self._history()[1]
        return replace(self, lag_pressure=new)

    def lag_change(self, x: np.ndarray) -> float:
        """Largest change of the lagged normal pressure that ``x`` implies, relative to the
        largest pressure (-). A point entering or leaving contact counts with its pressure,
        so a point that flips in and out with a negligible pressure (a sticking point
        near the edge of the contact) does not stall the passes."""
        d, _ = self._penetration(self.points(x))
        new = self.normal_stiffness * d
        scale = max(float(np.max(new)), 1e-300)
        return float(np.max(np.abs(new - self._history()[1]))) / scale

    def committed(self, x: np.ndarray) -> FlatPlates:
        """End of a converged step: return mapping of the anchors (stick / slip / free)."""
        p = self.points(x)
        d, _ = self._penetration(p)
        t = p[..., 1:]
        anchors, lag_pressure = (a.copy() for a in self._history())
        tau_c = self._slip_limit()
        s = t - anchors
        norm = np.linalg.norm(s, axis=-1)
        slip = (self.tangential_stiffness * norm > tau_c) & (lag_pressure > 0)
        excess = np.where(slip, norm - tau_c / self.tangential_stiffness, 0.0)
        anchors += np.where(
            slip[..., None], excess[..., None] * s / np.maximum(norm, 1e-300)[..., None], 0.0
        )
        free = d <= 0
        anchors[free] = t[free]
        return replace(self, anchors=anchors, lag_pressure=self.normal_stiffness * d)

    def lag_coupling(self, x: np.ndarray):
        """The friction forces' dependence on the normal pressure, at the lag ``x`` implies.

        With the slip limit tau_c = mu k_n d(x) taken at ``x`` itself (``relagged(x)``),
        a slipping point's tangential force w tau_c s/|s| also varies with its
        penetration d: d(force_t) / d(x_normal) = w mu k_n sign s/|s| (through the shape
        functions). This is the part the lagged energy's Hessian leaves out, and it is
        not symmetric (Coulomb friction has no potential). Returns a sparse (3N, 3N)
        matrix, or None when no point slips. Call on plates relagged at ``x``.
        """
        import scipy.sparse as sp

        if not (self.mu > 0) or np.isinf(self.mu) or self.anchors is None:
            return None
        p = self.points(x)
        d, sign = self._penetration(p)
        anchors, lag_pressure = self._history()
        tau_c = self._slip_limit()
        s = p[..., 1:] - anchors
        norm = np.linalg.norm(s, axis=-1)
        slip = (lag_pressure > 0) & (d > 0) & (self.tangential_stiffness * norm > tau_c)
        if not slip.any():
            return None
        f, q = np.nonzero(slip)
        # (points, 2): d(force_t at the point) / d(p_x at the point)
        coef = (self.weights[f, q] * self.mu * self.normal_stiffness * sign[f, q])[:, None] * (
            s[f, q] / norm[f, q][:, None]
        )
        shape = self.shape[q]  # (points, n)
        nodes = self.faces[f]  # (points, n)
        # rows: node a, component 1 or 2; cols: node b, component 0
        vals = shape[:, :, None, None] * shape[:, None, None, :] * coef[:, None, :, None]
        rows = np.broadcast_to((3 * nodes[:, :, None, None] + np.arange(1, 3)[None, None, :, None]),
                               vals.shape)  # fmt: skip
        cols = np.broadcast_to(3 * nodes[:, None, None, :], vals.shape)
        size = 3 * self.n_nodes
        return sp.csr_array((vals.ravel(), (rows.ravel(), cols.ravel())), shape=(size, size))

    def _slip_limit(self) -> np.ndarray:
        lag_pressure = self._history()[1]
        if np.isinf(self.mu):
            return np.full(lag_pressure.shape, np.inf)
        return self.mu * lag_pressure

    # -- energy ---------------------------------------------------------------------------
    def _terms(self, x: np.ndarray, second: bool):
        """The energy, and per contact point its gradient gq (F, Q, 3) and, if ``second``,
        its Hessian hq (F, Q, 3, 3) with respect to the point's position."""
        friction = self.mu > 0 and self.anchors is not None
        if friction:
            (anchors, lag), tau_c = self._history(), self._slip_limit()
        else:
            anchors, tau_c, lag = np.zeros((0, 0, 2)), np.zeros((0, 0)), np.zeros((0, 0))
        left = self.left
        return _contact_terms(
            self.points(x), self.weights, self.right, 0.0 if left is None else float(left),
            left is None, self.normal_stiffness, self.tangential_stiffness, friction,
            anchors, tau_c, lag, second,
        )  # fmt: skip

    def value(self, x: np.ndarray) -> float:
        return float(self._terms(x, False)[0])

    def value_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        energy, gq, _ = self._terms(x, False)
        return float(energy), face_gradient(self.shape, self.faces, gq, self.n_nodes)

    def hessian(self, x: np.ndarray, definite: bool = False) -> BlockHessian:
        """Exact Hessian (the contact and friction energies are convex: always PSD)."""
        _, _, hq = self._terms(x, True)
        touched = np.flatnonzero(np.any(hq.reshape(len(self.faces), -1) != 0, axis=1))
        f = self.faces[touched]
        blocks = face_blocks(self.shape, touched, hq)
        n = f.shape[1]
        rows = np.repeat(f, n, axis=1).ravel()
        cols = np.tile(f, (1, n)).ravel()
        return BlockHessian(self.n_nodes, rows, cols, blocks.reshape(-1, 3, 3))

    # -- measurements -----------------------------------------------------------------------
    def plate_forces(self, x: np.ndarray) -> tuple[float, float]:
        """Normal force (N) on the right and on the left plate (the mirror for a cut model)."""
        d, sign = self._penetration(self.points(x))
        f = self.normal_stiffness * self.weights * d
        right = float(np.sum(f[sign > 0]))
        left = right if self.left is None else float(np.sum(f[sign < 0]))
        return right, left

    def touching(self, x: np.ndarray) -> tuple[float | None, float]:
        """Plate positions (left, right) at first contact with the particle."""
        p = self.points(x)[..., 0]
        right = float(max(p.max(), x[np.unique(self.faces), 0].max()))
        left = None if self.left is None else float(min(p.min(), x[np.unique(self.faces), 0].min()))
        return left, right

    def n_contacts(self, x: np.ndarray) -> int:
        return int(np.sum(self._penetration(self.points(x))[0] > 0))


def flat_plates(
    mesh: Mesh,
    normal_stiffness: float,
    mu: float = 0.15,
    tangential_stiffness: float | None = None,
    mirrored: bool = False,
) -> FlatPlates:
    """Flat plates acting on the outer surface of ``mesh``, initially out of reach.

    ``mirrored=True``: the model is cut by x = 0 and only the right plate is simulated.
    """
    if not (np.isfinite(normal_stiffness) and normal_stiffness > 0):
        raise ValueError(f"normal_stiffness = {normal_stiffness!r} MPa/mm: must be > 0")
    if not (mu >= 0):
        raise ValueError(f"mu = {mu!r}: the friction coefficient must be >= 0 (inf: sticking)")
    kt = normal_stiffness if tangential_stiffness is None else tangential_stiffness
    faces, n, area = surface_quadrature(mesh)
    return FlatPlates(
        n_nodes=mesh.n_nodes, faces=faces, shape=n, weights=area,
        normal_stiffness=float(normal_stiffness), tangential_stiffness=float(kt), mu=float(mu),
        left=None if mirrored else -np.inf,
    )  # fmt: skip


def surface_quadrature(mesh: Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The contact points of ``mesh``'s outer surface: its faces (F, n), the shape
    functions at the 6 points of each face (Q, n) and their reference areas (F, Q), mm^2."""
    faces = np.ascontiguousarray(mesh.outer_faces)
    pts, wq = triangle_rule(4)
    n, dn = triangle_shape(pts, faces.shape[1])
    tangents = np.einsum("qak,fai->fqki", dn, mesh.nodes[faces])
    area = np.linalg.norm(np.cross(tangents[:, :, 0], tangents[:, :, 1]), axis=-1) * wq
    return faces, n, area


# -- kernels ------------------------------------------------------------------------------


@numba.njit(cache=True)
def face_points(shape, faces, x):
    """Positions (F, Q, 3) of the quadrature points: sum_a shape[q, a] x[faces[f, a]]."""
    n_f, n_q, n_a = faces.shape[0], shape.shape[0], shape.shape[1]
    p = np.zeros((n_f, n_q, 3))
    for f in range(n_f):
        for q in range(n_q):
            for a in range(n_a):
                node, s = faces[f, a], shape[q, a]
                for i in range(3):
                    p[f, q, i] += s * x[node, i]
    return p


@numba.njit(cache=True)
def _contact_terms(p, w, right, left, mirrored, kn, kt, friction, anchors, tau_c, lag, second):
    """Penalty contact and lagged Coulomb friction at each point (see the module doc):
    the energy, dE/dp (F, Q, 3) and, if ``second``, d2E/dp2 (F, Q, 3, 3) (else (0, 0, 3, 3)).
    ``left`` is ignored when ``mirrored``; ``anchors``, ``tau_c``, ``lag`` when not
    ``friction``."""
    n_f, n_q = p.shape[0], p.shape[1]
    gq = np.zeros((n_f, n_q, 3))
    hq = np.zeros((n_f, n_q, 3, 3) if second else (0, 0, 3, 3))
    e_normal, e_stick, e_slip = 0.0, 0.0, 0.0
    for f in range(n_f):
        for q in range(n_q):
            wq = w[f, q]
            d_right = p[f, q, 0] - right
            sign = 1.0
            d = d_right
            if not mirrored:
                d_left = left - p[f, q, 0]
                if not d_right >= d_left:
                    d, sign = d_left, -1.0
            d = max(d, 0.0)
            e_normal += wq * d * d
            gq[f, q, 0] = wq * kn * d * sign
            if second and d > 0:
                hq[f, q, 0, 0] = wq * kn
            if not (friction and lag[f, q] > 0):
                continue
            s1, s2 = p[f, q, 1] - anchors[f, q, 0], p[f, q, 2] - anchors[f, q, 1]
            norm = np.sqrt(s1 * s1 + s2 * s2)
            tc = tau_c[f, q]
            if kt * norm <= tc:  # sticks
                e_stick += wq * 0.5 * kt * norm**2
                gq[f, q, 1] += wq * kt * s1
                gq[f, q, 2] += wq * kt * s2
                if second:
                    hq[f, q, 1, 1] += wq * kt
                    hq[f, q, 2, 2] += wq * kt
            else:  # slips
                e_slip += wq * (tc * norm - tc**2 / (2 * kt))
                safe = max(norm, 1e-300)
                n1, n2 = s1 / safe, s2 / safe
                gq[f, q, 1] += wq * tc * n1
                gq[f, q, 2] += wq * tc * n2
                if second:
                    c = wq * tc / safe
                    hq[f, q, 1, 1] += c * (1.0 - n1 * n1)
                    hq[f, q, 1, 2] += c * (-n1 * n2)
                    hq[f, q, 2, 1] += c * (-n2 * n1)
                    hq[f, q, 2, 2] += c * (1.0 - n2 * n2)
    return 0.5 * kn * e_normal + e_stick + e_slip, gq, hq


@numba.njit(cache=True)
def face_gradient(shape, faces, gq, n_nodes):
    """The nodal gradient (N, 3) of per-point gradients gq (F, Q, 3)."""
    out = np.zeros((n_nodes, 3))
    for f in range(faces.shape[0]):
        for a in range(faces.shape[1]):
            node = faces[f, a]
            for q in range(shape.shape[0]):
                s = shape[q, a]
                for i in range(3):
                    out[node, i] += s * gq[f, q, i]
    return out


@numba.njit(cache=True)
def face_blocks(shape, touched, hq):
    """Node blocks (T, n, n, 3, 3) of the faces ``touched``: sum_q N_a N_b hq[f, q]."""
    n_q, n_a = shape.shape
    out = np.zeros((touched.shape[0], n_a, n_a, 3, 3))
    for t in range(touched.shape[0]):
        f = touched[t]
        for q in range(n_q):
            h = hq[f, q]
            for a in range(n_a):
                for b in range(n_a):
                    s = shape[q, a] * shape[q, b]
                    for i in range(3):
                        for j in range(3):
                            out[t, a, b, i, j] += s * h[i, j]
    return out
