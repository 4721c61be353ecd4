"""Plan the 3-link swing-up in Python, replay it open loop, and export everything."""

from drake_acrobot import default_params
from drake_acrobot.export import export_swingup
from drake_acrobot.simulate import compare_to_plan, replay_open_loop
from drake_acrobot.swingup import SwingUpProblem, plan_swingup

problem = SwingUpProblem(default_params(3), knots=41, duration=4.0)
plan = plan_swingup(problem, solver="auto", progress=print)
if not plan.success:
    raise SystemExit(f"swing-up failed: {plan.status}")
replay = replay_open_loop(problem.params, u_trajectory=plan.u_trajectory, x0=plan.x[0])
report = compare_to_plan(replay, plan.x_trajectory, problem.x_goal, plan.duration_s)
print(f"cost {plan.cost:.3f}, open-loop replay drifts 0.1 rad at t = {report.drift_time_s} s")
print("wrote", export_swingup(plan, "out/swingup_3link_py", replays={"open loop": replay},
                              replay_reports={"open loop": report}))
