"""Classic GP benchmarks to validate the engine (thesis 3.2.1.2).

Symbolic regression (Koza1, Koza3, Paige1, Keijzer12) and the artificial
ant (Santa Fe, Los Altos Hills); trail maps ship as package data.
"""

from common.gp.benchmarks._ant import AntProblem, ant_trace, load_trail
from common.gp.benchmarks._regression import REGRESSION_TARGETS, RegressionProblem, predict
from common.gp.benchmarks._runner import PROBLEMS, Problem, TrialResult, make_problem, run_trial

__all__ = [
    "PROBLEMS",
    "REGRESSION_TARGETS",
    "AntProblem",
    "Problem",
    "RegressionProblem",
    "TrialResult",
    "ant_trace",
    "load_trail",
    "make_problem",
    "predict",
    "run_trial",
]
