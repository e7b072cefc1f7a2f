"""Infotaxis benchmark: `python bench/infotaxis.py [--synthetic]` prints its figures.

Same as `plumeforge bench infotaxis --json [--synthetic]`; the last line is
one JSON object with step_us, table_build_us, episode_stable_x_realtime and,
with --synthetic, the synthetic-world success rates.
"""

import json
import sys

from common.benchmarking import bench_infotaxis

if __name__ == "__main__":
    result = bench_infotaxis(synthetic="--synthetic" in sys.argv)
    for key, value in result.items():
        print(f"{key:36s} {value}")
    print(json.dumps(result))
