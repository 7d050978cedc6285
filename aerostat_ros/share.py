"""Where the package's data folders are (msg_schemas/, config/, docs/): beside the package in a source checkout or
an editable install, else in the installed share/ directory (colcon's, found through the ament index, or the
Python prefix's)."""

from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = "aerostat_ros"


def share_path(folder: str) -> Path:
    """The data folder ``folder`` of the package; FileNotFoundError naming every place looked in."""
    here = Path(__file__).resolve().parent.parent / folder
    if here.is_dir():
        return here
    candidates = [Path(sys.prefix) / "share" / PACKAGE / folder]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.insert(0, Path(get_package_share_directory(PACKAGE)) / folder)
    except Exception:  # noqa: BLE001 - no ament index: fall back to the prefix
        pass
    for c in candidates:
        if c.is_dir():
            return c
    raise FileNotFoundError(f"{folder} not found (looked in {here} and {', '.join(map(str, candidates))})")
