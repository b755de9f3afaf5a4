"""The sympy derivation of the total system and the code generated from it.

* the committed ``sloshsim/_total_eqs.py`` is what the derivation produces today;
* the exact kinematics reduce to the paper's T (2.24) and V (2.26) for small φ;
* linearized, the equations are the linear spring-mass model of a tank in
  translation and pitch (docs/model.md §8);
* the force and moment from Newton's law equal Lagrange's −Q_y and −Q_φ;
* one mode in a translating tank is exactly today's equations (sloshsim.dynamics).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp  # a test dependency (the [test] extra), not the package's

from sloshsim import _derivation, _derivation_rigid, _rigid_eqs, _total_eqs, dynamics
from sloshsim.excitation import Prescribed
from sloshsim.model import BauerModel


@pytest.mark.parametrize(
    ("module", "derivation"), [(_total_eqs, _derivation), (_rigid_eqs, _derivation_rigid)], ids=["total", "rigid"]
)
def test_the_generated_module_is_what_the_derivation_gives(module, derivation):
    committed = Path(module.__file__).read_text(encoding="utf-8")
    assert derivation.generate_source() == committed, "run python scripts/derive_equations.py"


def _small_angle(expr, phi, order):
    c, s = sp.cos(phi), sp.sin(phi)
    if order == 0:
        return expr.subs({c: 1, s: 0})
    return expr.subs({c: 1 - phi**2 / 2, s: phi})


def test_exact_energies_reduce_to_the_papers_for_small_pitch():
    t, par, fn = _derivation.symbols()
    T, V, D = _derivation.energies(t, par, fn)
    Tp, Vp = _derivation.paper_energies(t, par, fn)
    phi = fn["phi"]
    at_cg = {par["zp"]: 0}
    # The paper's T keeps φ̇ but not the rotation of ẏ into the tank frame (cos φ → 1, sin φ → 0).
    assert sp.expand(_small_angle(T.subs(at_cg), phi, 0) - Tp) == 0
    # Its V is second order in φ, with the default paraboloid (g C / a = ω²) and the cubic spring.
    a, C, w, g = par["a"], par["C"], par["w"], par["g"]
    Vs = _small_angle(V.subs(at_cg).subs({par["p"]: 2, w: sp.sqrt(g * C / a)}), phi, 2)
    spring = par["al"] * g * C / a * a**2 * (fn["eta"] ** 2 + fn["zeta"] ** 2) ** 2 / 4  # k_n r⁴/4 per m_n
    diff = sp.expand(Vs - (Vp + spring))
    # Only terms of order φ³ and φ⁴ (from (1 − φ²/2) times a product with φ) may remain.
    assert sp.expand(diff.subs(phi, 0)) == 0
    assert sp.expand(sp.diff(diff, phi).subs(phi, 0)) == 0
    assert sp.expand(sp.diff(diff, phi, 2).subs(phi, 0)) == 0
    # The dissipation is the paper's (2.25): ½ c_n (ẋ² + ẏ² + ż²) per m_n, c_n = 2 m_n ω γ.
    eta, zeta = fn["eta"], fn["zeta"]
    rel = sp.Matrix([a * zeta, a * eta, C * a / 2 * (eta**2 + zeta**2)]).diff(t)
    assert sp.expand(D - par["w"] * par["ga"] * rel.dot(rel)) == 0


def test_linearized_equations_are_the_linear_spring_mass_model_in_translation_and_pitch():
    eq, par, sym = _derivation.equations()
    eps = sp.Symbol("eps")
    small = {
        sym[k]: eps * sym[k] for k in ("eta", "zeta", "etad", "zetad", "ydd", "s", "phid", "phidd", "etadd", "zetadd")
    }
    small[sym["c"]] = 1
    small[par["p"]] = 2  # the cubic spring is higher order (p = 1 would add α to the stiffness)
    a, H, zp, w, ga, g = (par[k] for k in ("a", "H", "zp", "w", "ga", "g"))
    G1, G2 = (sp.series(e.subs(small), eps, 0, 2).removeO().coeff(eps) for e in eq["G"])
    # ẍ_n + 2γω ẋ_n + ω² x_n = −(ÿ + (H_n − z_P) φ̈ − g φ), x_n = a η_n (sin φ ≈ φ).
    want1 = -(sym["ydd"] + (H - zp) * sym["phidd"] - g * sym["s"]) / a - w**2 * sym["eta"] - 2 * ga * w * sym["etad"]
    want2 = -(w**2) * sym["zeta"] - 2 * ga * w * sym["zetad"]
    assert sp.simplify(G1 - want1) == 0
    assert sp.simplify(G2 - want2) == 0
    assert eq["M"] == sp.Matrix(
        [
            [1 + par["C"] ** 2 * sym["eta"] ** 2, par["C"] ** 2 * sym["eta"] * sym["zeta"]],
            [par["C"] ** 2 * sym["eta"] * sym["zeta"], 1 + par["C"] ** 2 * sym["zeta"] ** 2],
        ]
    )


def test_newton_force_and_moment_are_lagranges_generalized_forces():
    rng = np.random.default_rng(3)
    for _ in range(50):
        a, C, H, zp = 0.15, rng.uniform(0, 3), rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 0.2)
        w, al, ga, p, g = rng.uniform(5, 20), rng.uniform(0, 1), rng.uniform(0, 0.1), int(rng.integers(1, 4)), 9.81
        state = rng.normal(scale=0.3, size=4)
        yd, ydd, phi, phid, phidd = rng.normal(size=5)
        c, s = np.cos(phi), np.sin(phi)
        pars = (a, C, H, zp, w, al, ga, p, g)
        G = _total_eqs.slosh_rhs(*pars, *state, ydd, c, s, phid, phidd)
        q = state[:2]
        qdd = np.linalg.solve(np.eye(2) + C * C * np.outer(q, q), G)
        fy, fz, fu, m_pitch, m_yaw, m_roll = _total_eqs.reactions(*pars, *state, ydd, c, s, phid, phidd, *qdd)
        Q_y, Q_phi = _total_eqs.generalized_forces(*pars, *state, yd, ydd, c, s, phid, phidd, *qdd)
        # The inertial lateral force from the tank-frame one: Y = cos φ Y' + sin φ Z'.
        assert -Q_y == pytest.approx(c * fy + s * fu, rel=1e-12, abs=1e-12 * (abs(fu) + abs(fy)))
        assert -Q_phi == pytest.approx(m_pitch, rel=1e-11, abs=1e-12 * (abs(fu) + abs(fy)))


def test_one_mode_in_a_translating_tank_is_todays_equation():
    rng = np.random.default_rng(11)
    for _ in range(50):
        model = BauerModel(
            radius=0.2,
            omega=rng.uniform(5, 15),
            C=rng.uniform(0, 3),
            alpha=rng.uniform(0, 1),
            gamma=rng.uniform(0, 0.1),
            order=int(rng.integers(1, 4)),
            height=rng.uniform(-0.1, 0.1),
        )
        state = rng.normal(scale=0.3, size=4)
        ydd = rng.normal()
        G = _total_eqs.slosh_rhs(
            model.radius,
            model.C,
            model.height,
            0.0,
            model.omega,
            model.alpha,
            model.gamma,
            model.order,
            model.gravity,
            *state,
            ydd,
            1.0,
            0.0,
            0.0,
            0.0,
        )
        q = state[:2]
        qdd = np.linalg.solve(dynamics.mass_matrix(model.C, q), G)
        ex = Prescribed(lambda t, ydd=ydd: ydd)
        want = dynamics.make_rhs(model, ex)(0.0, state)[2:]
        np.testing.assert_allclose(qdd, want, rtol=1e-12, atol=1e-12)
        # The force too: −m(ÿ_T + a η̈), −m a ζ̈, −m (z̈_rise + g) per unit mass.
        fy, fz, fu, *_ = _total_eqs.reactions(
            model.radius,
            model.C,
            model.height,
            0.0,
            model.omega,
            model.alpha,
            model.gamma,
            model.order,
            model.gravity,
            *state,
            ydd,
            1.0,
            0.0,
            0.0,
            0.0,
            *qdd,
        )
        zdd = model.C * model.radius * (q @ qdd + state[2:] @ state[2:])
        np.testing.assert_allclose(
            [fy, fz, fu],
            [-(ydd + model.radius * qdd[0]), -model.radius * qdd[1], -(zdd + model.gravity)],
            rtol=1e-12,
            atol=1e-12,
        )
