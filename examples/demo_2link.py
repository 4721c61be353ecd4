"""The main demo: check the 2-link model, simulate it passively; pictures under --out."""

import argparse
from pathlib import Path

import numpy as np

from drake_acrobot import default_params
from drake_acrobot.export import export_passive
from drake_acrobot.simulate import simulate_passive
from drake_acrobot.verify import format_report, verify_equations

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", default="out", help="parent folder for the results")
out = Path(parser.parse_args().out)

report = verify_equations(n_links=2, samples=300)
print(format_report(report))
result = simulate_passive(default_params(2), x0=[np.pi / 3, 0.0], duration=10.0)
print(f"passive run: energy drift {result.energy_drift:.2e}; "
      f"wrote {export_passive(result, out / 'passive_2link')}")
raise SystemExit(0 if report.passed else 1)
