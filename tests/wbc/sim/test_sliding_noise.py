"""The speed-dependent force noise of Ch. 4.3 (Fig. 4.8: about 0.6 N² still, 100 N² moving)."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.sim.sliding_noise import SlidingNoise


def test_variance_rises_from_the_static_to_the_moving_level() -> None:
    noise = SlidingNoise()
    assert noise.variance(0.0) == pytest.approx(0.6)
    assert noise.variance(1.0) == pytest.approx(100.0, rel=1e-9)
    speeds = np.linspace(0.0, 0.2, 50)
    assert np.all(np.diff([noise.variance(v) for v in speeds]) > 0)
    assert noise.variance(noise.speed_scale) == pytest.approx(0.6 + 99.4 * (1 - np.exp(-1)))


def test_samples_have_the_variance() -> None:
    noise, rng = SlidingNoise(), np.random.default_rng(0)
    for speed in (0.0, 0.05):
        samples = np.array([noise.sample(rng, speed) for _ in range(20_000)])
        assert np.var(samples) == pytest.approx(noise.variance(speed), rel=0.05)
        assert abs(np.mean(samples)) < 4 * np.sqrt(noise.variance(speed) / samples.size)


@pytest.mark.parametrize(
    ("kwargs", "speed", "match"),
    [({"speed_scale": 0.0}, 0.0, "speed_scale"), ({"static_variance": -1.0}, 0.0, "static_variance"), ({}, -0.1, "slide_speed")],
)
def test_bad_parameters_are_named(kwargs, speed, match) -> None:
    with pytest.raises(ValueError, match=match):
        SlidingNoise(**kwargs).variance(speed)
