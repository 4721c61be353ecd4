"""The stored best-known knots of ``benchmarks/reference/`` belong to the rows that read them."""

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import basin_reach  # noqa: E402  (benchmarks/basin_reach.py)
import goal_search  # noqa: E402  (benchmarks/goal_search.py)
import iteration_cost  # noqa: E402  (benchmarks/iteration_cost.py)
import quality  # noqa: E402  (benchmarks/quality.py)
import time_to_quality  # noqa: E402  (benchmarks/time_to_quality.py)

from drake_acrobot import default_params  # noqa: E402
from drake_acrobot.params import AcrobotParams  # noqa: E402
from drake_acrobot.stages import Mesh, Refine, StageReport  # noqa: E402
from drake_acrobot.strategy import DEFAULT_STRATEGY  # noqa: E402
from drake_acrobot.transcription import input_scale  # noqa: E402

STORED = sorted(quality.REFERENCE.glob("*.csv"))


def test_a_random_acrobot_reads_the_file_named_by_its_number():
    name = quality.problem_named(["random", "9"], 7)[0]
    assert quality.reference_path(name).name == "random_9.csv"
    assert quality.reference_path("3-link 4 s").name == "3-link_4_s.csv"


def test_a_row_with_a_tight_limit_is_the_note_chain_with_that_limit_and_names_itself():
    rows = dict(quality.problems(2, 0, 7, limits=(5.0,)))
    name = "2-link 4 s |u|<=5"
    problem = rows[name]
    plain = rows["2-link 4 s"]
    assert problem.params.torque_limit == (5.0,)
    assert replace(problem.params, torque_limit=10.0) == plain.params
    assert (problem.duration, problem.knots) == (plain.duration, plain.knots)
    assert quality.problem_named(name.split(), 7) == (name, problem)
    assert quality.problem_named(["2-link", "4", "|u|<=5"], 7)[0] == name
    assert quality.reference_path(name).name == "2-link_4_s_u_5.csv"


def test_a_random_acrobot_with_a_free_duration_is_that_acrobot_free_in_2_to_6_s():
    plain_name, plain = quality.problem_named(["random", "9"], 7)
    name, problem = quality.problem_named(["random", "9", "free"], 7)
    assert name == f"{plain_name} free 2-6 s"
    assert problem.params == plain.params and problem.knots == plain.knots
    assert (problem.duration, problem.min_duration, problem.max_duration) == (None, 2.0, 6.0)
    assert quality.problem_named(["random", "9", "free", "2-6", "s"], 7) == (name, problem)
    # the 4 s row's stored knots are not this row's: no best known, so it is not scored
    assert quality.stored_knots(problem, name) is None
    assert np.isnan(quality.best_known(problem, name, {}))


@pytest.mark.parametrize("words", [["2-link", "4", "|u|<=-1"], ["2-link", "4", "|u|<=x"],
                                   ["random", "9", "|u|<=5"], ["2-link", "4", "6"],
                                   ["random", "9", "6"], ["random", "9", "free", "x"]])
def test_an_unknown_row_is_refused_by_name(words):
    with pytest.raises(ValueError, match="unknown problem"):
        quality.problem_named(words, 7)


@pytest.mark.parametrize("path", STORED, ids=lambda p: p.name)
def test_every_stored_reference_is_read_by_its_own_row(path):
    row = quality.stored_row(path)
    if row is None:  # the note's acrobots: the file name is the row's
        row = path.stem.replace("_", " ")
        name, problem = quality.problem_named(row.split()[:2], 7)
    else:
        name, problem = quality.problem_named(row.split(" m=")[0].split(), 7)
    assert name == row
    assert quality.reference_path(name) == path
    data = np.loadtxt(path, delimiter=",")
    n, inputs = problem.params.n_links, len(problem.params.actuated_joints)
    assert data.shape[1] == 1 + 2 * n + inputs  # t, states, inputs
    assert data.shape[0] >= problem.knots  # the plan's own knots, at least the row's
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(problem.duration, rel=1e-9)
    assert np.all(np.abs(data[:, 2 * n + 1:]) <= np.asarray(problem.params.effort_limits) + 1e-6)


def test_a_reference_of_another_row_is_not_scored(tmp_path, monkeypatch):
    stored = quality.REFERENCE / "random_9.csv"
    monkeypatch.setattr(quality, "REFERENCE", tmp_path)
    (tmp_path / "random_9.csv").write_text(stored.read_text())
    name, problem = quality.problem_named(["random", "9"], 8)  # acrobot 9 of another seed
    assert quality.stored_row(tmp_path / "random_9.csv") != name
    assert np.isnan(quality.stored_cost(problem, name))


@pytest.mark.parametrize("ratio, knots_ok, expected", [
    (1.004, True, "yes"), (1.004, False, "NO (knots)"), (1.02, True, "NO"),
    (1.02, False, "NO"), (float("nan"), True, "NO")])
def test_a_plan_counts_as_within_only_with_its_knots_within_their_tolerance(
        ratio, knots_ok, expected):
    assert quality.verdict(ratio, knots_ok) == expected


def test_a_row_with_nothing_to_score_it_against_is_not_counted_within(monkeypatch, capsys):
    """Without the deep search, a row with no stored knots has only its own plan as its
    reference: it is printed unscored and not counted (scripted plans; nothing is solved)."""
    plan = argparse.Namespace(success=True, knots=49, duration_s=4.0, effort=50.0,
                              knot_integration_error=1e-3, knots_meet_tolerance=True,
                              work={"ipopt_iterations": 321})
    monkeypatch.setattr(quality, "plan_swingup", lambda problem, strategy: plan)
    monkeypatch.setattr(quality, "accurate_cost", lambda problem, plan: (50.0, 1e-5))
    monkeypatch.setattr(quality, "best_known", lambda problem, name, bests: (
        49.9 if name.startswith("random 2 ") else float("nan")))
    assert quality.main(["--random", "2", "--no-deep", "--only", "random"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].startswith("random 1 ") and out[1].endswith("no reference")
    assert out[2].startswith("random 2 ") and out[2].endswith("1.002 yes")
    assert out[-1].startswith("# within 1 % of the best known, knots within their "
                              "tolerance: 1/1 with an accurate reference")
    assert out[-1].endswith("; 1 unscored (no stored knots, no deep search)")


def _note_chain(**given):
    """time_to_quality's (name, problem) of the note's chain, its options as given."""
    args = argparse.Namespace(**{"links": 2, "problem": 4.0, "free": None,
                                 "torque_limit": None, **given})
    return time_to_quality.note_chain(args, argparse.ArgumentParser())


@pytest.mark.parametrize("given", [{}, {"torque_limit": 5.0}, {"problem": 6.0},
                                   {"free": (2.0, 6.0)}, {"links": 3}],
                         ids=["4 s", "limit 5", "6 s", "free", "3 links"])
def test_the_time_to_quality_names_the_note_chain_as_the_quality_table_does(given):
    """So that its default target is the row's stored best known."""
    name, problem = _note_chain(**given)
    assert quality.problem_named(name.split(), 7) == (name, problem)


def test_a_row_without_stored_knots_has_no_target_unless_one_is_given():
    name, problem = quality.problem_named(["random", "1"], 7)
    assert not quality.reference_path(name).exists()
    assert np.isnan(time_to_quality.target_of(name, problem, None))
    assert time_to_quality.target_of(name, problem, 99.5) == 99.5


def test_the_time_to_quality_tells_a_plan_that_does_not_re_solve_from_no_plan(
        monkeypatch, capsys):
    """A row with no target: the package's plans are counted, and those that re-solve
    accurately (every fine segment within ACCURATE) apart (scripted plans and peer; nothing
    is solved)."""
    outcomes = iter([(True, (float("nan"), float("inf"))), (False, None), (True, (50.0, 1e-5)),
                     (True, (40.0, 5e-3))])  # the last's fine grid misses ACCURATE

    def plan(problem, strategy):
        success, accurate = next(outcomes)
        return argparse.Namespace(success=success, duration_s=4.0, accurate=accurate,
                                  work={"solver_calls": 9, "ipopt_iterations": 321,
                                        "solver_time_s": 2.5})

    monkeypatch.setattr(time_to_quality, "plan_swingup", plan)
    monkeypatch.setattr(time_to_quality, "accurate_cost", lambda problem, plan: plan.accurate)
    monkeypatch.setattr(time_to_quality, "peer_time", lambda *args: (12.5, 0, float("nan"), 0))
    assert time_to_quality.main(["--row", "random", "1", "--repeats", "4"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("; 321 IPOPT iterations in 9 solver calls, 2.5 s of them")
    assert ("no target known: package planned 3/4 (1 re-solve accurately; cheapest 50.000) "
            "in ") in out[-2]
    assert out[-1] == ("# casadi: planned from 0/24 starts (cheapest nan), 12.50 s in all; "
                       "nothing to score")


def test_of_the_quality_table_only_the_dfki_acrobot_has_its_inputs_scaled():
    """So the table's other rows plan exactly as before input scaling (their factor is 1.0,
    and a factor of 1.0 builds the unscaled program)."""
    rows = quality.problems(2, 20, 7) + quality.problems(3, 0, 7) + [
        quality.problem_named(["chain", name], 7)
        for name in ("drake_acrobot", "dfki_acrobot", "chain_4link", "chain_5link")]
    scaled = [name for name, p in rows
              if input_scale(p.params, p.knots, p.nominal_duration) != 1.0]
    assert scaled == ["chain dfki_acrobot"]


def test_a_peer_whose_model_is_not_the_packages_is_refused_before_any_start(monkeypatch):
    """Scripted residual: a peer whose dynamics differ from the package's would plan another
    chain, so no start runs and the refusal names the peer and the difference."""
    problem = quality.problem_named(["chain", "drake_acrobot"], 7)[1]
    monkeypatch.setattr(time_to_quality, "peer_model_residual", lambda name, params: 31.0)
    monkeypatch.setitem(time_to_quality.PEERS, "casadi",
                        lambda *args: pytest.fail("a start ran on the wrong model"))
    with pytest.raises(SystemExit, match=r"casadi: the peer's model disagrees .* by 3\.1e\+01"):
        time_to_quality.peer_time("casadi", problem, 50.0, 2, 1)


def test_every_peer_plan_is_scored_by_its_re_solve_however_dear_on_its_grid(monkeypatch, capsys):
    """Scripted peer and scoring: a plan's effort on its own knots says little of where its
    fine-grid re-solve lands (docs/benchmarks.md, stop 52), so each plan is re-solved; a hit
    is counted by its accurate cost, the failed start by nothing, and each line says how long
    the (untimed) scoring took."""
    problem = quality.problem_named(["2-link", "4"], 7)[1]
    K = problem.knots
    dear = time_to_quality._Plan(np.zeros((4, K)), np.full((1, K), 9.0), 4.0)  # 324 on its grid
    outcomes = iter([(1.0, dear, "ok"), (2.0, None, "failed"), (0.5, dear, "ok")])
    accurate = iter([(53.9, 1e-5), (70.1, 1e-5)])
    monkeypatch.setattr(time_to_quality, "peer_model_residual", lambda name, params: 0.0)
    monkeypatch.setitem(time_to_quality.PEERS, "casadi", lambda *args: next(outcomes))
    monkeypatch.setattr(time_to_quality, "accurate_cost", lambda problem, plan: next(accurate))
    total, hits, best, plans = time_to_quality.peer_time("casadi", problem, 54.5, 3, 1)
    assert (total, hits, best, plans) == (3.5, 1, 53.9, 2)
    lines = capsys.readouterr().out.splitlines()[1:]
    assert lines[0].startswith("casadi start 1:  1.00 s, ok, accurate 53.900 (scored in ")
    assert lines[0].endswith(" s, not timed)")
    assert lines[1] == "casadi start 2:  2.00 s, failed, accurate nan"
    assert lines[2].startswith("casadi start 3:  0.50 s, ok, accurate 70.100 (scored in ")


def _chains_with_everything():
    """The quality table's chains and one with every feature: centres of mass, inertias,
    damping, mixed joint axes, an unactuated middle joint, one limit and one unlimited input."""
    mixed = AcrobotParams(masses=(1.2, 0.7, 0.9), lengths=(0.8, 1.1, 0.6), com=(0.3, 0.5, 0.2),
                          inertias=(0.05, 0.02, 0.01), damping=(0.1, 0.2, 0.05),
                          axes=(1, -1, 1), actuated_joints=(1, 3), torque_limit=(5.0, None))
    chains = [quality.problem_named(["chain", name], 7)[1].params
              for name in ("drake_acrobot", "dfki_acrobot", "chain_4link")]
    return [default_params(2), default_params(3), *chains, mixed]


@pytest.mark.parametrize("params", _chains_with_everything())
def test_the_casadi_peer_plans_the_chain_the_package_plans(params):
    """CasADi's closed form agrees with its own Lagrangian derivation and with the package's
    model (the bench extra; skipped without CasADi)."""
    casadi_hs = pytest.importorskip("casadi_hs", exc_type=ImportError)
    assert casadi_hs.check_dynamics(params) <= 1e-9
    assert casadi_hs.model_residual(params) <= time_to_quality.PEER_MODEL_TOLERANCE
    bounds = casadi_hs.effort_bounds(params.torque_limit, params.n_inputs)
    np.testing.assert_array_equal(bounds, params.effort_limits)


def test_the_quasi_newton_peer_is_casadi_with_the_packages_hessian(monkeypatch):
    """Scripted CasADi (no solve): ``casadi-lbfgs`` runs the same transcription and guess as
    ``casadi``, asking IPOPT for the limited-memory Hessian the package's IPOPT has."""
    calls = []

    def solve(params, **kwargs):
        calls.append(kwargs)
        K = kwargs["knots"]
        return argparse.Namespace(success=True, X=np.zeros((4, K)), U=np.zeros((1, K)),
                                  duration=kwargs["duration"], build_s=0.5, solve_s=1.0)

    monkeypatch.setitem(sys.modules, "casadi_hs", argparse.Namespace(solve_swingup_casadi=solve))
    problem = quality.problem_named(["2-link", "4"], 7)[1]
    guess = time_to_quality.random_guess(problem, np.random.default_rng(0))
    for name in ("casadi", "casadi-lbfgs"):
        seconds, plan, note = time_to_quality.PEERS[name](problem, guess)
        assert (seconds, plan.knots, note) == (1.5, problem.knots, "ok, T = 4.00 s")
    exact, quasi = calls
    assert (exact["hessian"], quasi["hessian"]) == ("exact", "limited-memory")
    assert {k: v for k, v in exact.items() if k not in ("hessian", "guess_x")} == \
        {k: v for k, v in quasi.items() if k not in ("hessian", "guess_x")}
    np.testing.assert_array_equal(exact["guess_x"], quasi["guess_x"])


def test_the_casadi_peer_refuses_an_unknown_hessian_and_hands_ipopt_the_quasi_newton_one(
        tmp_path):
    """The bench extra (skipped without CasADi): IPOPT's own list of the options it was
    given says limited-memory, with the package's tolerances (one iteration, nothing
    solved)."""
    casadi_hs = pytest.importorskip("casadi_hs", exc_type=ImportError)
    params = default_params(2)
    with pytest.raises(ValueError, match="hessian must be one of exact, limited-memory"):
        casadi_hs.solve_swingup_casadi(params, knots=11, hessian="bfgs")
    log = tmp_path / "ipopt.log"
    casadi_hs.solve_swingup_casadi(params, knots=11, hessian="limited-memory", ipopt_options={
        "output_file": str(log), "file_print_level": 3, "print_user_options": "yes",
        "max_iter": 1})
    given = dict(line.split()[:3:2] for line in log.read_text().splitlines()
                 if line.strip().endswith("yes") and " = " in line)
    assert given["hessian_approximation"] == "limited-memory"
    assert (float(given["tol"]), float(given["constr_viol_tol"])) == (1e-4, 1e-8)


IPOPT_TAIL = """Number of Iterations....: 28

Number of objective function evaluations             = 31
Total seconds in IPOPT (w/o function evaluations)    =      0.140
Total seconds in NLP function evaluations            =      0.168
"""


def test_the_iteration_cost_reads_ipopts_own_and_the_evaluations_time_per_iteration():
    stats = iteration_cost.parse_ipopt_log(IPOPT_TAIL)
    assert stats == {"iterations": 28, "ipopt_s": 0.140, "evaluations_s": 0.168}
    own, evaluations = iteration_cost.per_iteration(stats)
    assert own == pytest.approx(5.0) and evaluations == pytest.approx(6.0)
    older = IPOPT_TAIL.replace("Total seconds", "Total CPU seconds")  # IPOPT before 3.14
    assert iteration_cost.parse_ipopt_log(older) == stats
    with pytest.raises(ValueError, match="no time of its own"):
        iteration_cost.parse_ipopt_log(IPOPT_TAIL.splitlines()[0])


@pytest.mark.parametrize("ours, peer, expected", [
    (5.0, 10.0, "0.50"), (5.0, float("inf"), "0 (never)"),
    (float("inf"), 10.0, "inf (the package never)"),
    (float("inf"), float("inf"), "none (neither reaches it)"),
    (float("nan"), 10.0, "- (not run)"), (5.0, float("nan"), "- (not run)")])
def test_the_time_to_quality_ratio_says_which_side_never_got_there_or_did_not_run(
        ours, peer, expected):
    assert time_to_quality.ratio(ours, peer) == expected


@pytest.mark.parametrize("hits, starts", [(0, 24), (1, 24), (4, 24), (3, 96), (24, 24)])
def test_the_peers_hit_rate_interval_is_the_exact_binomial_one(hits, starts):
    low, high = time_to_quality.hit_rate_interval(hits, starts)
    assert low <= hits / starts <= high

    def tail(p, upper):  # summed here with integer binomial coefficients
        js = range(hits, starts + 1) if upper else range(hits + 1)
        return sum(math.comb(starts, j) * p**j * (1 - p)**(starts - j) for j in js)

    # No hit: the upper bound is 1 - 0.025^(1/n); every start a hit: the lower, 0.025^(1/n).
    if hits == 0:
        assert low == 0.0 and high == pytest.approx(1 - 0.025 ** (1 / starts))
    if hits == starts:
        assert high == 1.0 and low == pytest.approx(0.025 ** (1 / starts))
    if 0 < hits:
        assert tail(low, upper=True) == pytest.approx(0.025, rel=1e-6)
    if hits < starts:
        assert tail(high, upper=False) == pytest.approx(0.025, rel=1e-6)


def test_the_peers_expected_time_interval_holds_its_estimate_and_narrows_with_more_starts():
    # 1 hit in 24 starts of 0.4 s against 4 in 96: the same estimate, 9.6 s.
    few = time_to_quality.expected_interval(9.6, 1, 24)
    many = time_to_quality.expected_interval(38.4, 4, 96)
    assert few[0] < 9.6 < few[1] and many[0] < 9.6 < many[1]
    assert few[0] < many[0] and many[1] < few[1]
    assert time_to_quality.expected_interval(9.6, 0, 24)[1] == math.inf
    assert "95 %" in time_to_quality.interval(9.6, 1, 24)
    assert time_to_quality.interval(0.0, 0, 0) == ""
    assert time_to_quality.interval_ratio(5.0, 0.0, 0, 24) == ""
    assert time_to_quality.interval_ratio(5.0, 9.6, 1, 24) == " (95 %: 0.01-2.64)"
    with pytest.raises(ValueError, match="hits"):
        time_to_quality.hit_rate_interval(3, 2)


def test_the_goal_search_scores_its_cheapest_accurate_goal_against_the_notes_goal():
    home = quality.problem_named(["2-link", "4"], 7)[1]
    minus, plus = (replace(home, goal_turns=(k,)) for k in (-1, 1))
    rows = [(home, None, 54.0, 1e-4, 9.0), (minus, None, 48.4, 2e-3, 9.0),  # misses ACCURATE
            (plus, None, 52.4, 1e-4, 9.0)]
    label, ratio = goal_search.scored(rows, 54.0)
    assert label == "q2 = 2 pi" and ratio == pytest.approx(52.4 / 54.0)
    assert goal_search.scored(rows, float("nan")) == ("-", pytest.approx(float("nan"),
                                                                          nan_ok=True))
    assert goal_search.scored(rows[1:2], 54.0)[0] == "-"


def test_the_basin_reach_starts_from_the_stored_knots_on_each_grid_of_the_schedule():
    name, problem = quality.problem_named(["3-link", "4"], 7)
    t, x, u = quality.stored_knots(problem, name)
    assert t[-1] == pytest.approx(problem.duration) and x.shape == (len(t), 6)
    grid, xs, us = basin_reach.resampled(t, x, u, 11)
    assert np.allclose(np.diff(grid), problem.duration / 10) and xs.shape == (11, 6)
    assert np.allclose(xs[[0, -1]], x[[0, -1]]) and np.allclose(us[[0, -1]], u[[0, -1]])
    assert np.allclose(xs[5], [np.interp(grid[5], t, x[:, j]) for j in range(6)])
    assert basin_reach.default_grids(DEFAULT_STRATEGY, problem) == [11, 21, 41, 81]
    stages = basin_reach.reach_stages(DEFAULT_STRATEGY, problem, 21)
    refines = [s for s in stages if isinstance(s, Refine)]
    assert [s.knots for s in refines] == [21, 41, 81]  # from the grid on, to the problem's
    assert all(s.effort_scale == 1.0 and s.free_duration is None for s in refines)
    assert isinstance(stages[-1], Mesh) and stages[-1].rounds == DEFAULT_STRATEGY.rank_mesh_rounds
    assert [s.knots for s in basin_reach.reach_stages(DEFAULT_STRATEGY, problem, 81)[:-1]] == [81]


def test_there_are_no_stored_knots_where_none_or_another_rows_are_stored(tmp_path, monkeypatch):
    monkeypatch.setattr(quality, "REFERENCE", tmp_path)
    name, problem = quality.problem_named(["3-link", "4"], 7)
    assert quality.stored_knots(problem, name) is None
    (tmp_path / "3-link_4_s.csv").write_text("# row: 2-link 4 s\n0,0\n")  # another row's
    assert quality.stored_knots(problem, name) is None


@pytest.mark.parametrize("extra", [["--grids", "2"], ["--save", "FULL"], ["--problem", "4-link"]])
def test_the_basin_reach_refuses_bad_arguments_before_any_solve(extra, tmp_path, capsys):
    full = tmp_path / "full"
    full.mkdir()
    (full / "mine.csv").write_text("a user's file\n")
    args = ["--problem", "3-link", "4", *[str(full) if a == "FULL" else a for a in extra]]
    with pytest.raises(SystemExit) as stop:
        basin_reach.main(args)
    assert stop.value.code == 2
    assert (full / "mine.csv").read_text() == "a user's file\n"  # nothing overwritten
    assert "error:" in capsys.readouterr().err


@pytest.mark.parametrize("success, cost, worst, best, said", [
    (False, math.nan, math.inf, 54.0, "fails"), (True, 54.1, 1e-4, math.nan, "unscored"),
    (True, 54.3, 1e-4, 54.0, "holds"), (True, 56.8, 1e-4, 54.0, "leaves"),
    (True, 54.0, 2e-3, 54.0, "leaves"), (True, math.nan, math.inf, 54.0, "leaves"),
    (True, 47.0, 1e-4, 54.0, "cheaper")])
def test_the_basin_reach_says_what_a_path_from_the_stored_knots_did(success, cost, worst, best,
                                                                    said):
    assert basin_reach.verdict(success, cost, worst, best) == said


@pytest.mark.parametrize("expr, refiner", [(None, "ipopt"),
                                           ("replace(DEFAULT_STRATEGY, refiner='nlopt')", "nlopt")])
def test_the_basin_reach_refines_with_the_strategys_refiner_and_reads_the_knots_once(
        expr, refiner, monkeypatch, capsys):
    monkeypatch.setattr(basin_reach, "available_solvers", lambda: ["snopt", "ipopt", "nlopt"])
    name, problem = quality.problem_named(["3-link", "4"], 7)
    t, x, u = np.linspace(0.0, 4.0, 5), np.zeros((5, 6)), np.zeros((5, 3))
    reads, calls = [], []
    monkeypatch.setattr(basin_reach, "stored_knots", lambda p, n: reads.append(n) or (t, x, u))
    monkeypatch.setattr(basin_reach, "known_cost", lambda p, knots: 54.0)
    monkeypatch.setattr(basin_reach, "accurate", lambda p, *k: (54.2, 1e-4))

    def scripted(problem, begin, stages, strategy, chosen):
        calls.append(chosen)
        samples = basin_reach.resampled(t, x, u, stages[0].knots)
        return (StageReport("mesh", "stored", stages[0].knots, chosen, "numpy", True, "scripted",
                            54.1, 0.0, None, 0, samples),)

    monkeypatch.setattr(basin_reach, "run_path", scripted)
    assert basin_reach.main(["--grids", "11", "21", *(["--strategy", expr] if expr else [])]) == 0
    assert calls == [refiner, refiner] and reads == [name]  # one read for every grid
    assert capsys.readouterr().out.count("holds") == 2
