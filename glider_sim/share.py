"""Where the package's data files (config/, launch/, package.xml) are at run time."""
from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = 'glider_sim'


def share_dir() -> Path:
    """The directory holding ``config/`` and ``launch/``.

    A source checkout (``PYTHONPATH=repo``, ``pip install -e .``, ``colcon build
    --symlink-install``) uses the repository root, so edits to ``config/`` take
    effect without reinstalling. An installed tree (colcon, ``pip install .``)
    uses the package share directory from the ament index, or, for a
    ``pip install .`` into a venv without AMENT_PREFIX_PATH, ``<venv>/share/glider_sim``.
    """
    repo_root = Path(__file__).resolve().parent.parent
    if (repo_root / 'config').is_dir() and (repo_root / 'package.xml').is_file():
        return repo_root
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE))
    except (ImportError, LookupError, OSError) as error:
        # OSError: AMENT_PREFIX_PATH unset; LookupError: glider_sim not in the index.
        ament_error = error
    prefix_share = Path(sys.prefix) / 'share' / PACKAGE
    if (prefix_share / 'package.xml').is_file():
        return prefix_share
    raise FileNotFoundError(
        f"cannot find the {PACKAGE} share directory: {repo_root} is not a source "
        f"checkout, the ament index says: {ament_error}, and {prefix_share} has no "
        f"package.xml. Source the workspace's install/setup.bash or set "
        f"AMENT_PREFIX_PATH to the install prefix.")
