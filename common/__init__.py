"""plumeforge's pure library: configs, simulator, controllers, engines, statistics.

Importing it points numba's on-disk cache at a folder named by a hash of this
package's sources. numba invalidates a cached kernel only when the kernel's
own file changes, not when a function it inlines from another file does, so
after an edit it would silently run stale machine code. With one cache
folder per source version, every edit starts from a clean cache. Set
NUMBA_CACHE_DIR yourself to take over.
"""

import hashlib
import os
import sys
from pathlib import Path


def _numba_cache_dir() -> str:
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "plumeforge"
    return str(base / "numba" / digest.hexdigest()[:16])


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
    if "numba" in sys.modules:  # imported first: update its parsed config too
        sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
