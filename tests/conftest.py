"""Shared fixtures: the paper's weights and the nominal designs."""

import pytest

from balloonlqr.model import design_models as models, paper
from balloonlqr.design import synthesis
from balloonlqr.model.params import BalloonParams


@pytest.fixture(scope="session")
def nominal():
    return BalloonParams()


@pytest.fixture(scope="session")
def table2_designs(nominal):
    """Table 2 designs of both azimuth loops on the Table 1 parameters."""
    return {
        loop: synthesis.design(
            models.design_model(loop, nominal, motor=False), t["Q_diag"], t["R_diag"], t["dt"]
        )
        for loop, t in paper.TABLE2.items()
    }
