"""Running code in a new Python interpreter, for tests that look at what an import loads."""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any


def fresh(code: str) -> Any:
    """Run ``code`` in a new interpreter; it may bind ``out`` (JSON), which is returned.

    ``loaded`` is bound before ``code`` runs: a function giving the top-level names of the
    modules loaded so far.
    """
    script = (
        "import json, sys\n"
        "out = None\n"
        "def loaded():\n"
        "    return sorted({m.split('.')[0] for m in sys.modules})\n"
        f"{code}\n"
        "print(json.dumps(out))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True
    )
    return json.loads(done.stdout.splitlines()[-1])
