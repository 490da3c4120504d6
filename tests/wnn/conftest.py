"""Shared fixtures of the identifier tests: a known, stable, linear MIMO system."""
import pytest
from linear_system import LinearSystem


@pytest.fixture
def linear_system():
    return LinearSystem(seed=0)
