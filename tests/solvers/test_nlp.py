import numpy as np
import pytest

from solvers.nlp import CLEC_SAFETY_DB, clec_log_margin, log_i0, solve_minlp, solve_nlp
from solvers.result import Status
from usnet_opt.channel import clec_holds, clec_margin_db, small_scale_term_log
from usnet_opt.errors import InvalidParameterError, InvalidPositionsError, SolverUnavailableError, TooFewUAVsError
from usnet_opt.graph import is_connected, pairwise_distances
from usnet_opt.links import CLECLink

from tests.solvers.conftest import ANSWER_TOLERANCE, KNOWN_ANSWERS

pytestmark = pytest.mark.solver


def _has_bonmin() -> bool:
    import casadi

    return bool(casadi.has_nlpsol("bonmin"))


def test_log_i0_matches_scipy():
    from scipy.special import i0e

    x = np.concatenate([np.linspace(0, 10, 101), np.geomspace(10, 2400, 50)])
    exact = x + np.log(i0e(x))
    assert np.max(np.abs(log_i0(x) - exact)) < 1e-6


@pytest.mark.parametrize("form", ["rician", "printed"])
def test_log_space_margin_agrees_with_the_channel_model(form):
    import casadi

    link = CLECLink(form=form)
    distances = np.geomspace(0.01, 0.999 * link.range, 40)
    symbol = casadi.SX.sym("l")
    margin = casadi.Function("m", [symbol], [clec_log_margin(symbol, link.channel, form=form)])
    values = np.array([float(margin(d)) for d in distances])
    # Inside the range the CLEC holds, and the log form says so (with its safety margin).
    assert np.all(clec_holds(distances, link.channel, form=form))
    safe = clec_margin_db(distances, link.channel, form=form) > 10 * CLEC_SAFETY_DB
    assert np.all(values[safe] > 0)
    # Spot check of the closed form: log(B - L) - log p.
    d = distances[len(distances) // 2]
    expected = np.log(link.channel.link_budget_db - CLEC_SAFETY_DB - (link.channel.link_budget_db - clec_margin_db(d, link.channel, form="none"))) - small_scale_term_log(d, link.channel, form=form)
    assert float(margin(d)) == pytest.approx(float(expected), rel=1e-5)


def test_known_answers_threshold(known_answer):
    name, positions, optimum = known_answer
    result = solve_nlp(positions, time_limit=30)
    assert result.connected
    assert result.local_optimum == (optimum > 0)  # a connected swarm needs no IPOPT at all
    assert result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE), name
    assert result.status is Status.OPTIMAL  # certified by the bound, not by IPOPT


@pytest.mark.parametrize("form", ["rician", "printed"])
def test_exact_clec_two_points(form):
    link = CLECLink(form=form)
    distance = 200.0 if form == "rician" else 2.0
    positions = np.array([[0, 0, 0], [distance, 0, 0]])
    result = solve_nlp(positions, link_model=link, time_limit=30)
    assert result.connected and is_connected(result.targets, link)
    assert result.J_s_m == pytest.approx((distance - link.range) / 2, abs=1e-3)
    assert clec_holds(pairwise_distances(result.targets)[0, 1], link.channel, form=form)
    assert "local optimum" in result.details.note


def test_nlp_on_a_given_topology_and_start():
    positions = KNOWN_ANSWERS["three-collinear"][0]
    result = solve_nlp(positions, edges=np.array([[0, 1], [0, 2]]), time_limit=30)
    assert result.J_s_m == pytest.approx(140.0, abs=ANSWER_TOLERANCE)
    assert result.status is Status.FEASIBLE
    with pytest.raises(InvalidParameterError):
        solve_nlp(positions, start=np.zeros((2, 3)))


@pytest.mark.skipif(not _has_bonmin(), reason="this CasADi build has no Bonmin")
@pytest.mark.parametrize("name", ["two-points", "three-collinear", "uneven-collinear", "connected"])
def test_bonmin_known_answers(name):
    positions, optimum = KNOWN_ANSWERS[name]
    result = solve_minlp(positions, time_limit=30)
    assert result.connected
    assert result.J_s_m == pytest.approx(optimum, abs=ANSWER_TOLERANCE)


def test_bad_inputs(monkeypatch):
    two = KNOWN_ANSWERS["two-points"][0]
    with pytest.raises(TooFewUAVsError):
        solve_nlp(np.zeros((1, 3)))
    with pytest.raises(InvalidPositionsError):
        solve_nlp(np.array([[0, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(InvalidParameterError):
        solve_nlp(two, time_limit=0)
    with pytest.raises(InvalidParameterError):
        solve_minlp(np.random.default_rng(0).uniform(0, 1000, (20, 3)), max_uavs=12)
    import casadi

    monkeypatch.setattr(casadi, "has_nlpsol", lambda name: False)
    with pytest.raises(SolverUnavailableError):
        solve_nlp(two)
    with pytest.raises(SolverUnavailableError):
        solve_minlp(two)
