"""Cross-check the hand-derived 2- and 3-link equations against Drake's MultibodyPlant."""

from drake_acrobot.verify import format_report, verify_equations

for n_links in (2, 3):
    print(format_report(verify_equations(n_links=n_links, samples=300)), end="\n\n")
