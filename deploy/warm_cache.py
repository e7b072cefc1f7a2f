"""Fill numba's on-disk cache at image build time with one tiny evaluation.

Run it as the user the container runs as, with the same XDG_CACHE_HOME: the
package names the cache folder by a hash of its sources (common/__init__.py),
so the folder written here is the one `plumeforge worker` reads at start.
The machine code is for the build machine's CPU; on another CPU model numba
compiles again at a worker's first start (about a minute), nothing breaks.
"""

from __future__ import annotations

import math
import os
import time

from common.config import ExperimentConfig, load_experiment
from common.evolution import evaluate_payload, method_of


def warm() -> float:
    """Evaluate one individual of the bundled `quick` experiment once; seconds taken."""
    t0 = time.perf_counter()
    exp = ExperimentConfig.model_validate(
        {**load_experiment("quick").model_dump(), "population": 10, "evaluations": 1})
    engine = method_of(exp)
    fitness = evaluate_payload(exp.model_dump_json(), 0, 0, engine.ask(engine.init())[0]).fitness
    if math.isnan(fitness):  # the kernels ran but computed nothing usable
        raise SystemExit("warm-up evaluation returned NaN fitness")
    return time.perf_counter() - t0


def main() -> None:
    seconds = warm()
    print(f"numba cache warmed in {seconds:.1f} s: {os.environ['NUMBA_CACHE_DIR']}")


if __name__ == "__main__":
    main()
