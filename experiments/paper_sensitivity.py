"""Why three landmarks of the paper's diagram differ from ours: each unknown of the paper, measured.

    python experiments/paper_sensitivity.py [--out results/sensitivity] [--quick]

Runs :func:`stochgear.paper.sensitivity_report.sensitivity_study`: the jump, the end of the
quasi-periodic band, the first period doubling, the window nearest 0.74 and the
onset of persistent chaos against the integrator (rk4; dopri5 tight and at
ode45's default tolerances), the plot (section or maxima), the coupling ratio
m_c/m_i over 0.10-0.40 (together and apart, with the continuation's located
points), the initial state, the transient and the phases; then the coupling
that fits the paper's five landmarks, with profile intervals. Writes the
figures, the Datasets and sensitivity.md into --out and prints the section and
the wall time. ``--quick``: a coarse grid and short runs, for a check that it
runs (well under a minute once the kernels are compiled).
"""

from __future__ import annotations

import argparse

from stochgear.core.outputs import run_study
from stochgear.paper import sensitivity, sensitivity_report


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/sensitivity")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    return run_study(
        sensitivity_report.sensitivity_study, args.out, sensitivity.QUICK if args.quick else sensitivity.FULL
    )


if __name__ == "__main__":
    main()
