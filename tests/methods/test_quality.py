"""The outlier rule over a trial's residuals (bonepose.methods.quality)."""

import numpy as np

from bonepose.methods.quality import OUTLIER_FLOOR_M, OUTLIER_RELEASE, marker_outliers


def test_an_outlier_stays_out_while_its_residual_stays_high():
    """Hysteresis: a marker over the limit in frames 5-7 and still at two thirds of it in 8-11 is out in 5-11, back at 12
    (it was taken back at frame 8, where the knee jumped); a marker that never reaches the limit is never out."""
    r = np.full((20, 2), 0.002)
    r[5:8, 0] = 2 * OUTLIER_FLOOR_M
    r[8:12, 0] = (OUTLIER_RELEASE + 0.2) * OUTLIER_FLOOR_M
    r[12, 0] = 0.5 * OUTLIER_RELEASE * OUTLIER_FLOOR_M
    r[3, 1] = (OUTLIER_RELEASE + 0.2) * OUTLIER_FLOOR_M
    r[15, 0] = np.nan
    out = marker_outliers(r)
    assert np.flatnonzero(out[:, 0]).tolist() == list(range(5, 12)) and not out[:, 1].any()
