"""Plan the 2-link swing-up, then land it with TVLQR tracking and LQR balance."""

from drake_acrobot import default_params
from drake_acrobot.control import design_tracking, simulate_closed_loop, upright_report
from drake_acrobot.swingup import SwingUpProblem, plan_swingup

params = default_params(2)
plan = plan_swingup(SwingUpProblem(params), progress=print)
if not plan.success:
    raise SystemExit(f"swing-up failed: {plan.status}")
tracker = design_tracking(params, plan)
closed = simulate_closed_loop(params, tracker, x0=plan.x[0], duration=plan.duration_s + 5.0)
report = upright_report(closed)
print(f"closed loop: final error {report.final_error:.2e}, upright from {report.settle_time_s} s, "
      f"peak torque {report.peak_torque:.2f} N*m")
