"""Shared fixtures: an isolated CoACD cache, cheap CoACD settings, the upstream Allegro models."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hand_models import CoacdParams

UPSTREAM = {
    "menagerie": "menagerie_wonik_allegro/right_hand.xml",
    "simlab": "simlab_allegro_hand_description/allegro_hand_description_right.urdf",
    "hora": "hora/assets/allegro/allegro.urdf",
}


@pytest.fixture(scope="session", autouse=True)
def _cache(tmp_path_factory):
    """Every test session gets its own empty CoACD cache (TIPCAST_CACHE)."""
    old = os.environ.get("TIPCAST_CACHE")
    os.environ["TIPCAST_CACHE"] = str(tmp_path_factory.mktemp("tipcast_cache"))
    yield Path(os.environ["TIPCAST_CACHE"])
    if old is None:
        os.environ.pop("TIPCAST_CACHE", None)
    else:
        os.environ["TIPCAST_CACHE"] = old


@pytest.fixture(scope="session")
def upstream(shared_allegro) -> dict[str, Path]:
    """Paths of the upstream Allegro models by name: menagerie (MJCF), simlab and hora (URDF)."""
    return {k: shared_allegro / v for k, v in UPSTREAM.items()}


@pytest.fixture(scope="session")
def quick() -> CoacdParams:
    """Cheap CoACD settings (tests only): ~3 s on a concave tip."""
    return CoacdParams.quick()
