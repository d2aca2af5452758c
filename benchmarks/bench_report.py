"""What every command-timing benchmark reports the same way: the machine, and the JSON out.

Imported by the ``bench_*.py`` scripts, which run as scripts from this folder.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict[str, Any]:
    """Python version, CPU count and processor of this machine."""
    return {
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "processor": platform.processor(),
    }


def publish(report: dict[str, Any], name: str, write: bool = True) -> None:
    """Print ``report`` as JSON and, with ``write``, save it as ``results/<name>``."""
    text = json.dumps(report, indent=2)
    print(text)
    if write:
        RESULTS.mkdir(exist_ok=True)
        (RESULTS / name).write_text(text + "\n")
