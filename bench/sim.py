"""Simulator benchmark: `python bench/sim.py` prints the figures of docs/simulator.md.

Same as `plumeforge bench sim --json`; the last line is one JSON object with
gen_ms, instance_mb, stable_x_realtime and meandering_x_realtime.
"""

import json
import sys

from common.benchmarking import bench_sim

if __name__ == "__main__":
    episodes = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    result = bench_sim(episodes=episodes)
    for key, value in result.items():
        print(f"{key:32s} {value}")
    print(json.dumps(result))
