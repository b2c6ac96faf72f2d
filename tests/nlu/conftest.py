"""One trained pipeline per test session: loading it is the slow part (about half a second).

And the trainings test_build.py compares, started in the background as soon as its tests are
collected (tests/nlu/background.py), so that they are done, or nearly, when those tests run."""

from __future__ import annotations

import pytest

from nlu.understander import SpacyUnderstander
from tests.nlu.background import Trainings

SCENE = ("cup", "plate", "milk", "bowl", "fork", "spoon", "cereal box")
TRAININGS = pytest.StashKey[Trainings]()


@pytest.fixture(scope="session")
def understander() -> SpacyUnderstander:
    u = SpacyUnderstander()
    u.setup()
    return u


def _trainings(config: pytest.Config) -> Trainings:
    if TRAININGS not in config.stash:
        config.stash[TRAININGS] = Trainings()
    return config.stash[TRAININGS]


def pytest_collection_finish(session: pytest.Session) -> None:
    from tests.nlu import test_build

    if session.config.option.collectonly:
        return
    wanted = [t for item in session.items if item.nodeid.startswith("tests/nlu/test_build.py::")
              for t in test_build.trainings_of(item.name)]
    if wanted:
        _trainings(session.config).start(*wanted)


def pytest_unconfigure(config: pytest.Config) -> None:
    if TRAININGS in config.stash:
        config.stash[TRAININGS].close()


@pytest.fixture(scope="session")
def trainings(request: pytest.FixtureRequest) -> Trainings:
    """The session's background trainings (a test that finds its own not started starts it)."""
    return _trainings(request.config)
