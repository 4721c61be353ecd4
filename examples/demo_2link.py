"""The main demo: the 2-link swing-up (plan, open- and closed-loop replay, plots, animation)."""

import argparse
import sys

from drake_acrobot.cli import main

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", default="out/swingup_2link", help="output folder")
args = parser.parse_args()
sys.exit(main(["swingup", "--links", "2", "--track", "--out", args.out]))
