"""The note's passive 2-link run (q0 = [pi/3, 0]) on Drake; files in out/passive_2link."""

import numpy as np

from drake_acrobot import default_params
from drake_acrobot.export import export_passive
from drake_acrobot.simulate import simulate_passive

result = simulate_passive(default_params(2), x0=[np.pi / 3, 0.0], duration=10.0)
out = export_passive(result, "out/passive_2link")
print(f"energy drift {result.energy_drift:.2e}, wrote {out}")
