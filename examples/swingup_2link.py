"""The 2-link swing-up from Python: plan, replay open and closed loop, export to a folder."""

from drake_acrobot import default_params
from drake_acrobot.pipeline import run_swingup
from drake_acrobot.swingup import SwingUpProblem

run = run_swingup(SwingUpProblem(default_params(2)), track=True,
                  out="out/swingup_2link_py", progress=print)
if not run.plan.success:
    raise SystemExit(f"swing-up failed: {run.plan.status}")
print(f"cost {run.plan.cost:.3f}; open loop drifts 0.1 rad at "
      f"t = {run.reports['open loop'].drift_time_s} s; closed loop upright: {run.landed}")
