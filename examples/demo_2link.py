"""The main demo: the 2-link swing-up (plan, open-loop replay, plots, animation) in --out."""

import argparse
import sys

from drake_acrobot.cli import main

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--out", default="out/swingup_2link", help="output folder")
args = parser.parse_args()
sys.exit(main(["swingup", "--links", "2", "--out", args.out]))
