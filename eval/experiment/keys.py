"""Names of one episode: its journal key and the file stem of its trajectory and video files (one place, read
by the grid that writes the journal and by the journal that checks it)."""

from __future__ import annotations


def episode_key(tip: str, obj: str, tilt: float, index: int) -> str:
    """Journal key of one episode, e.g. ``aligned|cylinder|90|3`` (tilt in degrees)."""
    return f"{tip}|{obj}|{float(tilt):g}|{index}"


def key_stem(key: str) -> str:
    """File stem of an episode's files from its journal key (``|`` -> ``__``: ``aligned__cylinder__90__3``)."""
    return key.replace("|", "__")
