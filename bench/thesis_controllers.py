"""Validation success of the bundled thesis controllers here.

`python bench/thesis_controllers.py [instances]` validates Algorithms 6.1-6.8
(and the random-walk baseline) on the scenario each was evolved for, in the
stable environment and in the wind-tunnel arena of thesis 6.1, and prints a
Markdown table (docs/controllers.md shows its output).
"""

import sys

from common.config import load_environment
from common.controllers import load_named_controller
from common.controllers._compile import compile_controller
from common.controllers._evaluation import Scenario, validate

SCENARIOS = {  # controller: (start region, robots), thesis chapter 6
    "alg_6_1": ("corner", 1), "alg_6_2": ("border", 1), "alg_6_3": ("scattered", 1),
    "alg_6_4": ("corner", 3), "alg_6_5": ("border", 3), "alg_6_6": ("scattered", 3),
    "alg_6_7": ("border", 1), "alg_6_8": ("border", 3),
    "random_walk": ("corner", 1),
}

if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    print(f"| controller | start | robots | stable: success ({n} inst.) | median s "
          f"| wind tunnel: success | median s |")
    print("|---|---|---|---|---|---|---|")
    for name, (start, robots) in SCENARIOS.items():
        pset, genome = load_named_controller(name)
        ctl = compile_controller(pset, genome)
        cells = []
        for env in ("stable", "wind_tunnel"):
            s = validate(ctl, Scenario(load_environment(env), start, robots), n).summary()
            med = s["median_duration_s"]
            cells += [f"{s['success_rate']:.0%}", "-" if med is None else f"{med:.0f}"]
        print(f"| {name} | {start} | {robots} | " + " | ".join(cells) + " |")
