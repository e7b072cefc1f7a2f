"""Odour-search controllers: text files, compilation and the episode kernel.

See docs/controllers.md for the controller file format and the bundled
thesis controllers.
"""

from common.controllers._baseline import BASELINE_CONTROLLER, baseline_record
from common.controllers._compile import (
    CompiledController,
    ControllerCompileError,
    compile_controller,
    infotaxis_controller,
)
from common.controllers._episode import EpisodeResult, run_episode
from common.controllers._evaluation import (
    EvaluationOutcome,
    Scenario,
    ValidationResult,
    evaluate,
    outcome_error,
    validate,
    wilson_interval,
)
from common.controllers._fitness import fitness_of_terms
from common.controllers._library import (
    PRIMITIVE_SETS,
    controller_names,
    controllers_dir,
    load_controller,
    load_named_controller,
    primitives_of,
    write_controller,
)
from common.controllers._text import ControllerSyntaxError, parse_controller

__all__ = [
    "BASELINE_CONTROLLER",
    "PRIMITIVE_SETS",
    "CompiledController",
    "ControllerCompileError",
    "ControllerSyntaxError",
    "EpisodeResult",
    "EvaluationOutcome",
    "Scenario",
    "ValidationResult",
    "baseline_record",
    "compile_controller",
    "controller_names",
    "controllers_dir",
    "evaluate",
    "fitness_of_terms",
    "infotaxis_controller",
    "load_controller",
    "load_named_controller",
    "outcome_error",
    "parse_controller",
    "primitives_of",
    "run_episode",
    "validate",
    "wilson_interval",
    "write_controller",
]
