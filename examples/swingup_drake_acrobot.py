"""Drake's own acrobot (examples/acrobot/Acrobot.urdf from the drake wheel), read exactly and
swung up at 8 N*m; plots and animation in out/drake_acrobot/ (a thin script over the package)."""

from dataclasses import replace

from drake_acrobot.chains import drake_acrobot_urdf_path
from drake_acrobot.pipeline import run_swingup
from drake_acrobot.plant import load_acrobot, read_chain
from drake_acrobot.swingup import SwingUpProblem

params = replace(read_chain(load_acrobot(urdf_path=drake_acrobot_urdf_path())), torque_limit=8.0)
run = run_swingup(SwingUpProblem(params), track=True, out="out/drake_acrobot", progress=print)
if not run.plan.success:
    raise SystemExit(f"swing-up failed: {run.plan.status}")
print(f"cost {run.plan.cost:.3f} in {run.plan.duration_s:.2f} s; closed loop upright: {run.landed}")
