"""The tests exercise the source in this checkout, not a copy installed earlier."""

from __future__ import annotations

from pathlib import Path

import robots
import tasks
import wbc

CHECKOUT = Path(__file__).resolve().parent.parent


def test_the_packages_under_test_are_this_checkouts():
    for package in (robots, tasks, wbc):
        where = Path(package.__file__).resolve()
        assert where.is_relative_to(CHECKOUT / package.__name__), (
            f"{package.__name__} is imported from {where}, not from this checkout: "
            "install it editable (pip install -e '.[test]'), as the README says"
        )
