"""airdropsim: trajectory simulation of parachute airdrops of tube-launched UAVs.

Implements the 10-DOF Kane multibody model of Guo et al., PLoS One 21(3):e0343305
(2026), with rigid-body and point-mass baselines, release-point selection and
Monte Carlo dispersion.
"""

import hashlib
import os
import sys
from pathlib import Path

__version__ = "0.1.0"


def _numba_cache_dir() -> str:
    """A numba cache directory keyed by a hash of the package's source.

    numba's ``cache=True`` invalidates a cached kernel only when the file of that
    kernel changes, not when a function it calls in another module does.  Keying the
    cache directory by the hash of every source file of the package makes any edit
    start from a fresh cache.  An explicit ``NUMBA_CACHE_DIR`` is respected.
    """
    digest = hashlib.sha256(__version__.encode())
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.as_posix().encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    candidate = base / "airdropsim" / f"numba-{digest.hexdigest()[:16]}"
    try:
        candidate.mkdir(parents=True, exist_ok=True)
    except OSError:
        import tempfile  # only here: importing it costs the CLI's start-up

        candidate = Path(tempfile.gettempdir()) / "airdropsim" / candidate.name
        candidate.mkdir(parents=True, exist_ok=True)
    return str(candidate)


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
    if "numba" in sys.modules:
        # numba read its environment when it was imported, before this package (a
        # script that imports numba first): without this it would cache next to the
        # sources, by file, and load a kernel whose callees in other files changed
        sys.modules["numba"].core.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
