"""wbc.behaviours.lipm: the preview controller's CoM realises its ZMP reference (cart-table model)."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.behaviours.lipm import GRAVITY, com_from_zmp, preview_gains

DT, HEIGHT = 0.005, 0.88


def _steps() -> np.ndarray:
    ref = np.zeros((1200, 2))
    ref[400:, 0], ref[800:, 0] = 0.1, 0.2
    ref[600:, 1] = -0.05
    return ref


def test_the_zmp_follows_the_reference_and_the_com_settles_over_it():
    ref = _steps()
    com = com_from_zmp(ref, DT, HEIGHT)
    # Between the steps the ZMP is on its reference to 1 mm; the CoM ends at rest over the last one.
    settled = np.r_[450:590, 650:790, 850:1190]
    assert np.abs(com.zmp[settled] - ref[settled]).max() < 1e-3
    np.testing.assert_allclose(com.position[-1], ref[-1], atol=1e-3)
    assert np.abs(com.velocity[-1]).max() < 5e-3
    # The CoM moves before the ZMP steps: the preview.
    assert com.position[399, 0] > 0.01


def test_the_zmp_is_the_cart_table_model_of_the_com():
    com = com_from_zmp(_steps(), DT, HEIGHT)
    np.testing.assert_allclose(com.zmp, com.position - HEIGHT / GRAVITY * com.acceleration, atol=1e-12)


def test_sampling_between_samples_integrates_the_jerk_exactly():
    com = com_from_zmp(_steps(), DT, HEIGHT)
    for k in (10, 401, 777):
        c, cd, cdd = com.at((k + 1) * DT - 1e-12)
        np.testing.assert_allclose(c, com.position[k + 1], atol=1e-9)
        np.testing.assert_allclose(cd, com.velocity[k + 1], atol=1e-7)
        np.testing.assert_allclose(cdd, com.acceleration[k + 1], atol=1e-5)
    # Beyond the end the last sample is held.
    np.testing.assert_allclose(com.at(100.0)[0], com.position[-1])


def test_the_preview_gains_weigh_the_near_future_most():
    gains = preview_gains(DT, HEIGHT)
    assert gains.preview.shape == (320,)
    assert abs(gains.preview[-1]) < 1e-2 * abs(gains.preview[:10]).max()  # 1.6 s: 0.5 %


@pytest.mark.parametrize("bad", [np.zeros((1, 2)), np.zeros((5, 3)), np.full((5, 2), np.nan)])
def test_bad_references_are_refused(bad):
    with pytest.raises(ValueError, match="zmp_reference"):
        com_from_zmp(bad, DT, HEIGHT)
    with pytest.raises(ValueError, match="dt"):
        preview_gains(-1.0, HEIGHT)
