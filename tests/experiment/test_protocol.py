"""The compression protocol: closures, scaling invariance, limits, cut increments, the
paper's physics."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from inflatables.cli import main
from inflatables.experiment import setup as experiment_setup
from inflatables.experiment.curve import run_curve
from inflatables.experiment.protocol import Inflated, PressureLimitError, Protocol, SolverStats
from inflatables.experiment.schedule import Compressions
from inflatables.experiment.setup import experiment
from inflatables.experiment.steps import CompressionStep, InflationStep, compress, inflate
from inflatables.geometry.meshing import mesh_particle
from inflatables.geometry.particles import TypeI
from inflatables.models.continuum import ContinuumModel
from inflatables.models.network import SpringModel
from inflatables.solvers import SolverOptions
from inflatables.units import PSI_IN_KPA, kpa_to_mpa


def test_closures_follow_the_experiments():
    """Default: the experiments' 2 mm of plate travel whatever the size (10% of 2R for
    type I, 5% for the 40 mm type II discs); max_strain gives a fraction of 2R instead."""
    for radius in (10.0, 20.0):
        closures = Protocol((0.0,)).closures(radius=radius)
        assert np.allclose(closures, [0.35, 0.70, 1.05, 1.40, 1.75, 2.0])
        assert Protocol((0.0,)).fit_window(radius) == 2.0
    by_strain = Protocol((0.0,), max_strain=0.1)
    assert by_strain.closures(20.0)[-1] == pytest.approx(4.0)
    assert by_strain.fit_window(20.0) == pytest.approx(4.0)
    assert Protocol((0.0,), closure=1.0).closures(20.0)[-1] == 1.0
    assert Protocol((0.0,), closure=3.0, fit_closure=1.5).fit_window(20.0) == 1.5
    assert Protocol((0.0,), fit_max_strain=0.025).fit_window(20.0) == pytest.approx(1.0)


def test_closure_beyond_the_particle_is_refused():
    with pytest.raises(ValueError, match=r"closure = 6 mm: allowed range \(0, 5 mm\]"):
        Protocol((0.0,), closure=6.0).closures(radius=5.0)
    with pytest.raises(ValueError, match="default, the experiments'"):
        Protocol((0.0,)).closures(radius=1.5)
    with pytest.raises(ValueError, match="fit_max_strain = 0.1: the fit window"):
        Protocol((0.0,), fit_max_strain=0.1).fit_window(radius=20.0)  # 4 mm > 2 mm


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"pressures": (0.0, -1e-3)}, "pressures"),
        ({"pressures": (1e-3, 2e-3)}, "start at 0"),
        ({"pressures": (0.0, 2e-3, 1e-3)}, "increase"),
        ({"pressures": (0.0,), "step": 0.0}, "step"),
        ({"pressures": (0.0,), "max_strain": 0.8}, "max_strain"),
        ({"pressures": (0.0,), "max_strain": 0.1, "fit_max_strain": 0.2}, "fit_max_strain"),
        ({"pressures": (0.0,), "closure": -1.0}, "closure = -1.0 mm"),
        ({"pressures": (0.0,), "closure": 2.0, "max_strain": 0.1}, "give one"),
        ({"pressures": (0.0,), "closure": 2.0, "fit_closure": 3.0}, "fit_closure"),
        ({"pressures": (0.0,), "fit_closure": 1.0, "fit_max_strain": 0.05}, "give one"),
        ({"pressures": (0.0,), "moving": "top"}, "moving"),
        ({"pressures": (0.0,), "contact_threshold": -0.1}, r"contact_threshold = -0.1 N"),
        ({"pressures": (0.0,), "closure": 3.0, "contact_threshold": 0.1}, "give the fit window"),
    ],
)
def test_bad_protocol_options_are_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        Protocol(**kwargs)


def test_bad_solver_and_model_options_are_named():
    with pytest.raises(ValueError, match="solver"):
        SolverOptions(method="lbfgs")
    with pytest.raises(ValueError, match="a = 1.5"):
        SpringModel(a=1.5)
    with pytest.raises(ValueError, match="construction"):
        SpringModel(construction="per-edge")
    with pytest.raises(ValueError, match="u_l"):
        SpringModel(u_l=-1.0)


@pytest.mark.slow
def test_k_is_proportional_to_size_at_fixed_ratios(paper_particle, coarse_mesh):
    """Same mesh scaled by s, fixed modulus (u_l ~ s^3), plate step ~ s: k(s) = s k(1)."""
    pressures = (0.0, 2.0e-3)
    curves = []
    for s in (1.0, 1.5):
        model = SpringModel(a=0.0, u_l=0.018 * 8 * s**3)  # 8: coarse mesh holds 2 kPa
        curves.append(
            run_curve(
                paper_particle.scaled(s),
                model,
                coarse_mesh.scaled(s),
                Protocol(pressures, step=0.35 * s, max_strain=0.1),  # closure ~ s
            )
        )
    assert np.allclose(curves[1].stiffness / curves[0].stiffness, 1.5, rtol=1e-6)
    r0 = [r.radius for r in curves[0].records]
    r1 = [r.radius for r in curves[1].records]
    assert np.allclose(np.array(r1) / r0, 1.5, rtol=1e-9)


@pytest.mark.slow
def test_pressure_beyond_the_limit_is_an_error(paper_particle, coarse_mesh):
    # one spring per unique edge on a 2 mm mesh: Y ~ 3 kPa, cannot hold 1 psi
    model = SpringModel(a=0.0, u_l=0.018, construction="unique")  # the literal u_l
    with pytest.raises(PressureLimitError, match="cannot be held"):
        run_curve(
            paper_particle,
            model,
            coarse_mesh,
            Protocol((0.0, PSI_IN_KPA * 1e-3)),
            SolverOptions(max_time=20),
        )


@pytest.mark.slow
def test_a_curve_up_to_the_limit_keeps_the_pressures_it_holds(paper_particle, coarse_mesh):
    """With ``up_to_limit`` the curve ends at the highest pressure held, the limit recorded;
    its sweeps (run in two processes while the inflation searched for the limit) are those
    of a curve asked for the held pressures only, one process, to the last digit."""
    model = SpringModel(a=0.0, u_l=0.018, construction="unique")  # cannot hold 1 psi
    held = (0.0, 0.3e-3)  # MPa
    solver = SolverOptions(max_time=20)
    curve = run_curve(paper_particle, model, coarse_mesh, Protocol((*held, PSI_IN_KPA * 1e-3)),
                      solver, jobs=2, up_to_limit=True)  # fmt: skip
    assert curve.limit is not None and "cannot be held" in curve.limit["message"]
    assert curve.limit["held_kPa"] == pytest.approx(0.3)
    plain = run_curve(paper_particle, model, coarse_mesh, Protocol(held), solver, jobs=1)
    assert plain.limit is None
    assert np.array_equal(curve.pressures, plain.pressures)
    assert np.array_equal(curve.stiffness, plain.stiffness)
    for a, b in zip(curve.records, plain.records, strict=True):
        assert np.array_equal(a.forces, b.forces) and np.array_equal(a.inflated, b.inflated)
    with pytest.raises(PressureLimitError, match="cannot be held"):  # one pressure held
        run_curve(paper_particle, model, coarse_mesh, Protocol((0.0, PSI_IN_KPA * 1e-3)),
                  solver, jobs=2, up_to_limit=True)  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("r_over_t, sign", [(0.0, -1), (2.0, +1)])
def test_paper_physics_sign_of_dk_dp_for_a0(r_over_t, sign):
    """a = 0: k falls with p at r/t = 0 and rises at r/t = 2 (paper Fig. 6, Sec. III B)."""
    spec = TypeI.from_ratios(r_over_t=r_over_t)
    mesh = mesh_particle(spec, 1.0, 0)
    curve = run_curve(spec, SpringModel(a=0.0), mesh, Protocol((0.0, 0.4 * PSI_IN_KPA * 1e-3)))
    change = curve.stiffness[1] / curve.k0 - 1
    assert sign * change > 0.02  # measured: -0.087 at r/t = 0, +0.049 at r/t = 2
    assert 0.1 < curve.k0 < 0.4  # N/mm


def test_limit_point_is_recognised_from_the_pressure_volume_path():
    """A thin neo-Hookean balloon, p = 2 mu (t/R)(1/l - 1/l^7), has its pressure maximum at
    l = 7^(1/6) = 1.383: approaching it, dp/dV -> 0 and the diagnosis says limit point;
    far from it, it does not."""
    from inflatables.experiment.steps import _limit_diagnosis

    lam = np.linspace(1.0, 1.37, 12)
    p = 2 * 0.03 * 0.1 * (1 / lam - lam**-7)
    v = 4 / 3 * np.pi * (10 * lam) ** 3
    assert "a limit point" in _limit_diagnosis(list(zip(p, v, strict=True)))
    early = _limit_diagnosis(list(zip(p[:3], v[:3], strict=True)))  # slope still 69%
    assert "not a limit point" in early
    assert "Too few" in _limit_diagnosis([(0.0, 1.0), (0.1, 2.0)])


@pytest.mark.slow
def test_compression_increments_are_cut_when_they_do_not_converge():
    """With Newton limited to 6 iterations per pass, some 0.35 mm closures fail and are
    halved; the curve completes and k agrees with the uncut run to 1e-4 (the friction path
    is finer, so not exactly)."""
    spec = TypeI.from_ratios(r_over_t=2.0)
    model = ContinuumModel()
    mesh = mesh_particle(spec, 2.0, 0, *model.mesh_options)
    protocol = Protocol((0.0,))
    plain = run_curve(spec, model, mesh, protocol, SolverOptions(), jobs=1)
    cut = run_curve(spec, model, mesh, protocol, SolverOptions(max_iterations=6), jobs=1)
    assert plain.solver_stats["cuts"] == 0 and cut.solver_stats["cuts"] >= 1  # measured 3
    assert np.isclose(cut.k0, plain.k0, rtol=1e-4)  # measured 8e-6
    assert len(cut.records[0].forces) == len(plain.records[0].forces)  # protocol closures only


def _k0(tmp_path, name, pressures, jobs, mesh_size):
    out = tmp_path / name
    code = main(["simulate", "--mesh-size", str(mesh_size), "--pressures", pressures, "--jobs",
                 str(jobs), "--no-vtu", "--quiet", "--out", str(out)])  # fmt: skip
    assert code == 0
    with open(out / "force_displacement.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["pressure_kPa"]) == 0]
    return rows[0]["k_N_per_mm"], [r["force_N"] for r in rows]


@pytest.mark.slow
@pytest.mark.parametrize("mesh_size", [2.0, 1.0])
def test_k0_does_not_depend_on_the_other_pressures_nor_on_jobs(tmp_path, mesh_size):
    """The same p = 0 sweep whatever else is asked and however it runs: every compression
    sweep starts from a fresh factoriser (it once inherited the inflation's shift and gave
    0.18953 or 0.18832 N/mm on the 2 mm mesh depending on the pressures and --jobs)."""
    runs = [("0,0.5psi", 1), ("0,0.2psi", 1), ("0,0.1,0.2psi", 1), ("0,0.2psi", 2)]
    if mesh_size == 1.0:
        runs = [("0,0.2psi", 1), ("0,0.2psi", 2)]
    results = [_k0(tmp_path, f"run{i}", p, j, mesh_size) for i, (p, j) in enumerate(runs)]
    assert all(r == results[0] for r in results), results  # identical to the last digit


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_job_hands_each_pressure_to_its_callback_in_order(paper_particle, coarse_mesh, jobs):
    """The callback sees each pressure's record once, in order of pressure, and they are
    the curve's records (the spring network: a curve in a second)."""
    seen = []
    pressures = tuple(kpa_to_mpa(p) for p in (0.0, 2.0, 4.0))
    curve = run_curve(paper_particle, SpringModel(a=0.0), coarse_mesh, Protocol(pressures),
                      jobs=jobs, callback=seen.append)  # fmt: skip
    assert [r.pressure for r in seen] == list(pressures)
    assert all(a is b for a, b in zip(seen, curve.records, strict=True))


def test_the_steps_yield_one_equilibrium_at_a_time(paper_particle, coarse_mesh):
    """A step is a ramp: the inflation yields each pressure as it is reached (a consumer
    may stop after the first), the compression each of the protocol's closures; run to the
    end they are :func:`inflate` and :func:`compress`, to the bit."""
    model = SpringModel(a=0.0)
    exp = experiment(paper_particle, model, coarse_mesh, Protocol((0.0, kpa_to_mpa(3.0))))
    stats = SolverStats()
    first = next(iter(InflationStep(exp).generate(exp.factoriser(), stats)))
    assert first.pressure == 0.0 and stats.equilibria == 1
    states = inflate(exp, exp.factoriser(), SolverStats(), lambda n: None)
    assert np.array_equal(first.x, states[0].x)
    closed = list(CompressionStep(exp, states[1].pressure, states[1].x).generate(SolverStats()))
    assert [c.closure for c in closed] == list(exp.closures)
    sweep = compress(exp, states[1].pressure, states[1].x)
    assert np.array_equal(sweep.forces, [0.0, *(c.force for c in closed)])
    assert np.all(np.diff(sweep.forces) >= 0) and sweep.forces[-1] > 0  # harder as they close


@pytest.mark.slow
def test_a_sweep_on_the_factoriser_its_process_kept_is_a_fresh_ones():
    """A process keeps its sweeps' factoriser from one sweep of a mesh to the next (the
    pattern and analysis, not the numeric state): the 3 kPa sweep run after the p = 0
    one in the same process gives the forces it gives on a fresh factoriser, to the bit."""
    spec = TypeI.from_ratios(r_over_t=0.0)
    model = ContinuumModel()
    mesh = mesh_particle(spec, 2.0, 0, *model.mesh_options)
    exp = experiment(spec, model, mesh, Protocol((0.0, kpa_to_mpa(3.0))))
    states = inflate(exp, exp.factoriser(), SolverStats(), lambda n: None)
    experiment_setup._SWEEP_FACTORISER.clear()
    fresh = compress(exp, states[1].pressure, states[1].x)
    assert exp.sweep_factoriser() is exp.sweep_factoriser()  # kept, by the mesh's ordering
    compress(exp, states[0].pressure, states[0].x)
    again = compress(exp, states[1].pressure, states[1].x)  # on the p = 0 sweep's factoriser
    assert np.array_equal(again.forces, fresh.forces) and np.array_equal(again.x, fresh.x)
    assert again.iterations == fresh.iterations


class _RecordingPool:
    """A pool that records which sweep it is handed (and runs none)."""

    def __init__(self):
        self.handed: list[float] = []

    def apply_async(self, func, args, callback=None, error_callback=None):
        self.handed.append(args[0][1])  # the task's pressure


def test_free_workers_take_the_highest_pressure_inflated_so_far():
    """Two jobs: while this process inflates, one sweep runs at a time (the inflation is
    the other job); each worker that frees up takes the highest pressure waiting, and when
    the inflation is over both workers sweep, so short low-pressure sweeps end the curve."""

    class Experiment:  # what Compressions reads of one
        protocol = Protocol(tuple(kpa_to_mpa(v) for v in (0.0, 1.0, 2.0, 3.0, 4.0)))
        closures = np.array([0.35])

    compressions = Compressions(Experiment(), 2, lambda n: None)
    if not compressions.parallel:
        pytest.skip("this platform cannot fork worker processes")
    pool = compressions.pool = _RecordingPool()
    for kpa in (0.0, 1.0, 2.0):
        compressions.submit(Inflated(kpa_to_mpa(kpa), np.zeros((1, 3)), 0))
    assert pool.handed == [0.0]  # 1 and 2 kPa wait: the other core inflates
    compressions._finished(None)  # the worker frees up: the highest waiting is 2 kPa
    assert pool.handed == [0.0, kpa_to_mpa(2.0)]
    for kpa in (3.0, 4.0):
        compressions.submit(Inflated(kpa_to_mpa(kpa), np.zeros((1, 3)), 0))
    assert len(pool.handed) == 2
    compressions.inflated()  # the inflation's core is free: 4 kPa goes out at once
    assert pool.handed == [kpa_to_mpa(v) for v in (0.0, 2.0, 4.0)]
    compressions._finished(None)
    compressions._finished(None)
    assert pool.handed == [kpa_to_mpa(v) for v in (0.0, 2.0, 4.0, 3.0, 1.0)]


def test_one_moving_plate_gives_the_same_forces(paper_particle, coarse_mesh):
    """The materials tester moves one plate; closing both by half is the same equilibrium
    translated along x (planes, a translation-invariant energy), so the same forces."""
    model = SpringModel(a=0.0)
    protocol = {"pressures": (0.0, 2.0e-3), "closure": 0.7}
    both, one = (
        run_curve(paper_particle, model, coarse_mesh, Protocol(**protocol, moving=m), jobs=1)
        for m in ("both", "one")
    )
    for a, b in zip(both.records, one.records, strict=True):
        assert np.allclose(b.forces, a.forces, rtol=1e-6, atol=1e-9)
        assert np.allclose(b.forces_other_plate, b.forces, rtol=1e-6, atol=1e-9)
    shift = one.records[0].compressed[:, 0] - both.records[0].compressed[:, 0]
    assert np.allclose(shift, -0.35, atol=1e-5)  # the right plate moved all 0.7 mm


def test_one_moving_plate_needs_both_plates_simulated(paper_particle):
    from inflatables.geometry.meshing import mesh_particle
    from inflatables.models.continuum import ContinuumModel

    mesh = mesh_particle(paper_particle, 3.0, seed=0, order=2, symmetry="eighth")
    with pytest.raises(ValueError, match="moving = 'one'.*symmetry 'full'"):
        run_curve(paper_particle, ContinuumModel(), mesh, Protocol((0.0,), moving="one"))


def test_a_contact_threshold_reads_k_from_where_the_force_reaches_it(paper_particle):
    """The option moves only the fit: the same force curve, read from the threshold."""
    from inflatables.experiment.analysis import fit_stiffness, fit_stiffness_after_threshold

    p = (0.0, float(kpa_to_mpa(0.5 * PSI_IN_KPA)))
    model = ContinuumModel()
    coarse_mesh = mesh_particle(paper_particle, 3.0, 0, *model.mesh_options)
    window = {"closure": 2.8, "fit_closure": 2.0}
    plain = run_curve(paper_particle, model, coarse_mesh, Protocol(p, **window), jobs=1)
    read = run_curve(paper_particle, model, coarse_mesh,
                     Protocol(p, **window, contact_threshold=0.05), jobs=1)  # fmt: skip
    for a, b in zip(plain.records, read.records, strict=True):
        assert np.array_equal(a.forces, b.forces)
        assert a.stiffness == fit_stiffness(a.closures, a.forces, 2.0)[0]
        k, _, d0 = fit_stiffness_after_threshold(b.closures, b.forces, 2.0, 0.05)
        assert b.stiffness == k and 0 < d0 < 0.8
        assert b.stiffness > a.stiffness  # the soft first contact is skipped
    with pytest.raises(ValueError, match="past the closure of 2.1 mm"):
        run_curve(paper_particle, model, coarse_mesh,
                  Protocol(p[:1], closure=2.1, fit_closure=2.0, contact_threshold=0.05), jobs=1)


def test_the_contact_threshold_option_takes_newtons(tmp_path):
    from inflatables.commands.options import force_newtons

    assert force_newtons("100mN") == pytest.approx(0.1) and force_newtons("0.2N") == 0.2
    assert force_newtons("0.3") == 0.3
    code = main(["simulate", "--mesh-size", "3", "--pressures", "0", "--no-vtu",
                 "--contact-threshold", "-1N", "--out", str(tmp_path / "bad")])  # fmt: skip
    assert code != 0 and not (tmp_path / "bad").exists()


def test_a_stiffer_silicone_is_the_same_particle_at_a_scaled_pressure(paper_particle):
    """Every modulus times s (the constants; K and the contact penalty follow E) at the
    pressure s p: the same displacements, every force times s. The similarity that
    ``benchmarks/contact_threshold.py`` reads a softer silicone from."""
    import dataclasses

    s = 1.5
    base = ContinuumModel()
    stiff = ContinuumModel(material=dataclasses.replace(
        base.material, constants=tuple(s * c for c in base.material.constants)))  # fmt: skip
    mesh = mesh_particle(paper_particle, 3.0, 0, *base.mesh_options)
    p = float(kpa_to_mpa(0.4 * PSI_IN_KPA))
    a = run_curve(paper_particle, base, mesh, Protocol((0.0, p)), jobs=1)
    b = run_curve(paper_particle, stiff, mesh, Protocol((0.0, s * p)), jobs=1)
    for ra, rb in zip(a.records, b.records, strict=True):
        assert rb.radius == pytest.approx(ra.radius, rel=1e-8)
        np.testing.assert_allclose(rb.forces, s * ra.forces, rtol=1e-6, atol=1e-9)
        assert rb.stiffness == pytest.approx(s * ra.stiffness, rel=1e-6)
