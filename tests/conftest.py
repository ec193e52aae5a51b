"""Shared fixtures: where the public source data are, and the voted TP-1538 tables."""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"
TP1538 = SHARED / "data" / "tp1538"


@pytest.fixture(scope="session")
def tp1538_dir() -> Path:
    """The TP-1538 transcriptions (skips the test when ../shared is absent)."""
    if not TP1538.is_dir():
        pytest.skip(f"public source data not found at {TP1538}")
    return TP1538


@pytest.fixture(scope="session")
def voted_tables(tp1538_dir: Path):
    """TP-1538 tables voted from the three transcriptions, on their own grids."""
    from highalpha.builders.tp1538 import build_voted_tables

    return build_voted_tables(tp1538_dir)


@pytest.fixture(scope="session")
def f16_model():
    """The bundled default model."""
    from highalpha.aero import load_model

    return load_model("f16")
