"""Side by side with FElupe: the same particle, the same discrete problem, both solvers.

The type I particle (r/t = 0, the paper's neo-Hookean C10 = 30 kPa with K = 1000 mu), its
eighth with the three symmetry planes, 10-node tetrahedra with the element-constant
pressure and dilatation (P2/P0: ours the mean-dilatation energy with the dilatations as
condensed Newton unknowns, FElupe's ``SolidBodyNearlyIncompressible``, its recommended
element for a nearly incompressible solid), the follower pressure on the cavity faces
(FElupe's ``SolidBodyPressure``), every free node's force below the same tolerance
(1e-10 mu h^2 N), one core (BLAS, numba and FElupe single-threaded).

1. **inflation** 0 -> 0.5 -> 1 psi from the undeformed mesh;
2. **one frictionless closure step**: from each code's own 1 psi state, the plate at first
   contact moved 0.175 mm (a 0.35 mm closure of the two plates), flat penalty plates.

FElupe lacks two parts this needs, written here in a few lines each:

- a face region for tetrahedra (its ``RegionBoundary`` raises ``NotImplementedError``
  for them): the 10-node tetrahedra of the cavity faces, reordered so that the face is
  the reference face t = 0, with a 6-point triangle rule placed on it, outward area
  vectors and weights;
- the plates: our face-quadrature penalty plates (:mod:`inflatables.terms.flat_plates`)
  as a FElupe item (their gradient and Hessian assembled into its system), so that both
  codes solve the same contact problem.

FElupe gets its best linear solver: CHOLMOD (the same cvxopt build ours uses) with the
symbolic analysis kept while the pattern is unchanged; its default is SciPy's SuperLU.
Runs are interleaved, ``--repeat`` times each (default 3); the script prints both
medians, the ratio, the Newton iterations and the factorisations per equilibrium of each
code, and the agreement of the answers (cavity volume, plate force).

    pip install -e '.[bench]'
    .venv/bin/python benchmarks/peer_felupe.py [--mesh-size 1.0] [--repeat 3]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"  # one core for both, before numpy and numba start

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

try:
    import felupe as fem
except ImportError:  # pragma: no cover - an optional extra
    sys.exit("benchmarks/peer_felupe.py needs FElupe: pip install -e '.[bench]'")
import cvxopt  # noqa: E402
import cvxopt.cholmod  # noqa: E402

from inflatables import PRESETS, ContinuumModel, TypeI  # noqa: E402
from inflatables.core.elements import TET10_EDGES, triangle_rule  # noqa: E402
from inflatables.core.energy import Total  # noqa: E402
from inflatables.geometry.meshing import mesh_particle  # noqa: E402
from inflatables.models.contact import FlatContact  # noqa: E402
from inflatables.solvers import dof_permutation  # noqa: E402
from inflatables.solvers.linear import Cholesky, fill_reducing_ordering  # noqa: E402
from inflatables.solvers.policies import Equilibrium  # noqa: E402
from inflatables.terms.pressure import PressureLoad, cavity_volume  # noqa: E402
from inflatables.units import PSI_IN_KPA  # noqa: E402

PRESSURES = (0.5 * PSI_IN_KPA * 1e-3, PSI_IN_KPA * 1e-3)  # MPa
CLOSURE = 0.35  # mm, both plates together
#: ours (gmsh) -> VTK/FElupe order of a 10-node tetrahedron: edges (1,3) and (2,3) swap
TO_VTK = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]


# -- FElupe: what it lacks ---------------------------------------------------------------


class QuadraticTetraFaces(fem.Region):
    """A FElupe region on faces of 10-node tetrahedra: each face's tetrahedron reordered
    so that the face is its reference face t = 0 (corners 0, 1, 2; mid-edge nodes 4, 5,
    6), the volume element evaluated at a triangle rule on that face, and the area
    vectors ``dA`` pointing out of the solid (as FElupe's boundary regions provide)."""

    def __init__(self, points: np.ndarray, tets: np.ndarray, faces: np.ndarray):
        cells = _face_cells(tets, faces)
        mesh = fem.Mesh(points, cells, "tetra10")
        rs, w = triangle_rule(4)
        quadrature = fem.quadrature.Scheme(np.column_stack([rs, np.zeros(len(rs))]), w)
        super().__init__(mesh, fem.QuadraticTetra(), quadrature, grad=True)
        da = np.cross(self.dXdr[:, 0], self.dXdr[:, 1], axis=0) * w.reshape(-1, 1)
        # outward: away from the corner opposite the face
        face_centre = points[cells[:, :3]].mean(axis=1)
        away = (face_centre - points[cells[:, 3]]).T  # (3, C)
        sign = np.sign(np.einsum("iqc,ic->qc", da, away))
        self.dA = da * sign
        self.dV = np.linalg.norm(self.dA, axis=0)
        self.normals = self.dA / self.dV


def _face_cells(tets: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """For each 6-node face, its tetrahedron in VTK order with the face as corners 0-2."""
    owner = {}
    for t, tet in enumerate(tets):
        for opposite in range(4):
            corners = [tet[i] for i in range(4) if i != opposite]
            owner[tuple(sorted(corners))] = (t, tet[opposite])
    cells = np.empty((len(faces), 10), dtype=np.int64)
    for f, face in enumerate(faces):
        t, d = owner[tuple(sorted(face[:3]))]
        tet = tets[t]
        mid = {}
        for k, (i, j) in enumerate(TET10_EDGES):
            mid[frozenset((tet[i], tet[j]))] = tet[4 + k]
        a, b, c = face[:3]
        cells[f] = [a, b, c, d] + [mid[frozenset(e)] for e in ((a, b), (b, c), (c, a), (a, d),
                                                               (b, d), (c, d))]  # fmt: skip
    return cells


class PlatesItem:
    """Our penalty plates as a FElupe item (an energy: its gradient is the internal force)."""

    def __init__(self, field, plates, nodes: np.ndarray):
        self.field, self.plates, self.nodes = field, plates, nodes
        self.results = fem.mechanics._helpers.Results()
        self.assemble = fem.mechanics._helpers.Assemble(vector=self._vector, matrix=self._matrix)

    def _x(self) -> np.ndarray:
        return self.nodes + self.field[0].values

    def _vector(self, field=None, **_):
        if field is not None:
            self.field = field
        g = self.plates.value_and_gradient(self._x())[1]
        return sp.csr_matrix(g.reshape(-1, 1))

    def _matrix(self, field=None, **_):
        if field is not None:
            self.field = field
        return self.plates.hessian(self._x()).tocsr()


class Cholmod:
    """CHOLMOD for FElupe's reduced systems, keeping the symbolic analysis per pattern."""

    def __init__(self):
        self.pattern = None
        self.symbolic = None
        self.factorizations = 0

    def __call__(self, a, b):
        lower = sp.tril(sp.csc_matrix(a), format="csc")
        lower.sort_indices()
        pattern = (lower.indptr.copy(), lower.indices.copy())
        coo = lower.tocoo()
        matrix = cvxopt.spmatrix(cvxopt.matrix(coo.data), cvxopt.matrix(coo.row.astype(np.int64)),
                                 cvxopt.matrix(coo.col.astype(np.int64)), lower.shape)  # fmt: skip
        same = self.pattern is not None and all(
            np.array_equal(p, q) for p, q in zip(pattern, self.pattern, strict=True)
        )
        if not same:
            self.symbolic = cvxopt.cholmod.symbolic(matrix)
            self.pattern = pattern
        cvxopt.cholmod.numeric(matrix, self.symbolic)
        self.factorizations += 1
        rhs = cvxopt.matrix(np.asarray(b, dtype=float).ravel().copy())
        cvxopt.cholmod.solve(self.symbolic, rhs)
        return np.asarray(rhs).ravel()


def felupe_check(tol: float):
    """FElupe's convergence check replaced by ours: every free node's force below ``tol``."""

    def check(dx, x, f, xtol, ftol, dof1=None, dof0=None, items=None, eps=1e-3):
        r = np.array(f, dtype=float).ravel()
        if dof0 is not None:
            r[dof0] = 0.0
        fmax = float(np.sqrt((r.reshape(-1, 3) ** 2).sum(axis=1)).max())
        return float(np.linalg.norm(np.concatenate([np.ravel(v) for v in dx]))), fmax, fmax < tol

    return check


# -- the two codes -------------------------------------------------------------------------


class Problem:
    def __init__(self, mesh_size: float):
        self.spec = TypeI.from_ratios(r_over_t=0.0)
        material = PRESETS["paper-neo-hookean"]
        self.model = ContinuumModel(material=material, contact=FlatContact(friction=0.0))
        self.mesh = mesh_particle(self.spec, mesh_size, seed=0, order=2, symmetry="eighth")
        self.built = self.model.build(self.mesh, self.spec)
        self.mu = material.shear_modulus
        self.bulk = material.bulk_modulus
        self.tol = 1e-10 * self.built.force_scale  # N
        self.volume = cavity_volume(self.mesh)
        self.ordering = dof_permutation(
            fill_reducing_ordering(self.mesh.nodes, self.mesh.coupled_pairs)
        )

    def plates_for(self, x: np.ndarray):
        plates = self.built.contact.with_anchors(x)
        _, right = plates.touching(x)
        return plates.moved(None, right - CLOSURE / 2)

    def answers(self, x: np.ndarray, plates) -> tuple[float, float]:
        """Cavity volume of the whole particle (mm^3), force on one whole plate (N)."""
        return 8 * self.volume.value(x), 4 * plates.plate_forces(x)[0]


def ours(problem: Problem):
    """Inflation then the closure step; returns times, iterations and the answers."""
    b = problem.built
    linear = Cholesky(problem.ordering)
    solve = Equilibrium("newton", problem.tol, fixed=b.fixed, dilatation=b.dilatation)
    x, iterations, factorizations = problem.mesh.nodes.copy(), 0, 0
    start = time.perf_counter()
    for p in PRESSURES:
        res = solve(Total((b.elastic, PressureLoad(problem.volume, p))), x, "inflation",
                    linear=linear)  # fmt: skip
        x, iterations = res.x, iterations + res.iterations
        factorizations += res.stats["factorizations"]
    t_inflate = time.perf_counter() - start
    inflated = problem.answers(x, problem.plates_for(x))[0]
    plates = problem.plates_for(x)
    load = PressureLoad(problem.volume, PRESSURES[-1])
    closing = Equilibrium("newton", problem.tol, fixed=b.fixed, dilatation=b.dilatation,
                          max_step=0.5 * problem.mesh.mean_edge_length())  # fmt: skip
    start = time.perf_counter()
    res = closing(Total((b.elastic, load, plates)), x, "closure", linear=linear)
    t_close = time.perf_counter() - start
    answers = problem.answers(res.x, plates)
    return (t_inflate, iterations, inflated, t_close, res.iterations, answers, factorizations,
            res.stats["factorizations"])  # fmt: skip


def felupe(problem: Problem):
    """The same with FElupe 11 (its nearly incompressible solid, follower pressure)."""
    mesh = problem.mesh
    points = mesh.nodes
    region = fem.RegionQuadraticTetra(fem.Mesh(points, mesh.tets[:, TO_VTK], "tetra10"))
    field = fem.FieldContainer([fem.Field(region, dim=3)])
    solid = fem.SolidBodyNearlyIncompressible(fem.NeoHooke(mu=problem.mu), field,
                                              bulk=problem.bulk)  # fmt: skip
    faces = QuadraticTetraFaces(points, mesh.tets, mesh.cavity_faces)
    boundary = fem.FieldContainer([fem.Field(faces, dim=3)])
    pressure = fem.SolidBodyPressure(boundary)
    bounds = fem.dof.symmetry(field[0])
    dof0, dof1 = fem.dof.partition(field, bounds)
    ext0 = fem.dof.apply(field, bounds, dof0)
    cholmod, check = Cholmod(), felupe_check(problem.tol)
    common = dict(dof1=dof1, dof0=dof0, ext0=ext0, solver=cholmod, check=check, maxiter=60,
                  verbose=0)  # fmt: skip
    iterations = 0
    start = time.perf_counter()
    for p in PRESSURES:
        pressure.update(p)
        res = fem.newtonraphson(field, items=[solid, pressure], **common)
        if not res.success:
            raise RuntimeError(f"FElupe inflation to {p} MPa did not converge")
        field, iterations = res.x, iterations + res.iterations
    t_inflate = time.perf_counter() - start
    inflation_factorizations = cholmod.factorizations
    x = points + field[0].values
    inflated = problem.answers(x, problem.plates_for(x))[0]
    plates = PlatesItem(field, problem.plates_for(x), points)
    start = time.perf_counter()
    res = fem.newtonraphson(field, items=[solid, pressure, plates], **common)
    t_close = time.perf_counter() - start
    if not res.success:
        raise RuntimeError("FElupe closure step did not converge")
    x = points + res.x[0].values
    return (
        t_inflate,
        iterations,
        inflated,
        t_close,
        res.iterations,
        problem.answers(x, plates.plates),
        inflation_factorizations,
        cholmod.factorizations - inflation_factorizations,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh-size", type=float, default=1.0, help="mm (default 1)")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    problem = Problem(args.mesh_size)
    free = int((~problem.built.fixed).sum())
    print(f"type I r/t = 0, paper neo-Hookean (mu = {1e3 * problem.mu:g} kPa, K = "
          f"{problem.bulk:g} MPa), eighth model, {len(problem.mesh.tets)} 10-node tetrahedra, "
          f"{free} free DOFs; tolerance {problem.tol:.1e} N on every node; FElupe "
          f"{fem.__version__} with CHOLMOD; one core")  # fmt: skip
    ours(problem)  # compile the kernels once
    runs: dict[str, list] = {"ours": [], "felupe": []}
    for _ in range(args.repeat):
        runs["ours"].append(ours(problem))
        runs["felupe"].append(felupe(problem))
    for what, t_i, it_i, fac_i, n in (("inflation 0 -> 0.5 -> 1 psi", 0, 1, 6, len(PRESSURES)),
                                      ("closure step 0.35 mm", 3, 4, 7, 1)):  # fmt: skip
        a = statistics.median(r[t_i] for r in runs["ours"])
        b = statistics.median(r[t_i] for r in runs["felupe"])
        counts = {
            code: f"{runs[code][0][it_i] / n:.1f} iterations, {runs[code][0][fac_i] / n:.1f} "
            "factorisations per equilibrium" for code in runs
        }  # fmt: skip
        print(
            f"{what:28s} ours {a:6.2f} s ({counts['ours']}), FElupe {b:6.2f} s "
            f"({counts['felupe']}): ours {b / a:.2f}x faster"
        )
    (_, _, v_ours, _, _, (vc_ours, f_ours), *_) = runs["ours"][0]
    (_, _, v_fe, _, _, (vc_fe, f_fe), *_) = runs["felupe"][0]
    print(
        f"inflated cavity volume: ours {v_ours:.10g} mm^3, FElupe {v_fe:.10g} mm^3 "
        f"(relative difference {abs(v_ours / v_fe - 1):.1e})"
    )
    print(
        f"after the closure step: cavity {vc_ours:.10g} / {vc_fe:.10g} mm^3 "
        f"({abs(vc_ours / vc_fe - 1):.1e}), plate force {f_ours:.10g} / {f_fe:.10g} N "
        f"({abs(f_ours / f_fe - 1):.1e})"
    )


if __name__ == "__main__":
    main()
