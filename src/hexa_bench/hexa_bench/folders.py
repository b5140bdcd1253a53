"""Output folders: made, and proved writable, before anything is run into them."""

from __future__ import annotations

from pathlib import Path


def ensure_writable(folder: Path) -> None:
    """Create folder and write a file into it; raises OSError saying why it cannot be used."""
    folder.mkdir(parents=True, exist_ok=True)
    probe = folder / '.write-test'
    probe.write_text('')
    probe.unlink()


def run_bag(results: Path) -> Path:
    """The bag of a hexa_suite run whose results folder is `results` (the bench records into recording/)."""
    return results / 'recording' / 'bag'
