"""Hypothesis keeps its caches outside the source tree (a change under src/ would make bootstrap rebuild)."""

import os
import tempfile
from pathlib import Path

os.environ.setdefault('HYPOTHESIS_STORAGE_DIRECTORY', str(Path(tempfile.gettempdir()) / 'hexa_hypothesis'))
