"""The recordings open in the real Rerun web viewer, in headless Chromium.

The viewer draws everything on a canvas, so what it shows is judged from the
screenshot: its pixels (the 3D view is not blank) and the words tesseract
reads in it (the `frame` timeline, the blueprint's view titles).
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from bonepose.viz.recording import APP_ID
from helpers import ROOT
from viewer_helpers import browser_missing, ocr, screenshot, serve

pytestmark = [pytest.mark.browser, pytest.mark.slow]

#: The 3D view's region in a 1280x800 screenshot with the default blueprint.
VIEW_3D = (slice(70, 640), slice(210, 660))
#: Console messages expected offline: the page's requests to outside hosts fail.
OFFLINE_NOISE = ("ERR_NAME_NOT_RESOLVED", "Failed to fetch", "ERR_CONNECTION_REFUSED", "net::ERR_")


@pytest.fixture(scope="module", autouse=True)
def needs_browser():
    why = browser_missing()
    if why and os.environ.get("CI"):
        pytest.fail(f"CI must run the browser test: {why}")
    if why:
        pytest.skip(why)


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    """Where the screenshots go (a temporary folder: the tests write nothing into the repository)."""
    return tmp_path_factory.mktemp("screenshots")


@pytest.fixture(scope="module")
def blank_rrd(tmp_path_factory):
    """A recording with the same app id and no data: the blank-canvas reference."""
    import rerun as rr
    import rerun.blueprint as rrb

    path = tmp_path_factory.mktemp("blank") / "blank.rrd"
    rec = rr.RecordingStream(APP_ID, recording_id="blank", send_properties=False)
    rec.save(
        path,
        default_blueprint=rrb.Blueprint(
            rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="3D"), rrb.TimeSeriesView(origin="/angles")),
            rrb.TimePanel(timeline="frame"),
        ),
    )
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Y_UP, static=True)
    rec.flush()
    rec.disconnect()
    return path


def _shoot(shots: Path, name: str, *files: Path) -> tuple[np.ndarray, dict, str]:
    out = shots / f"{name}.png"
    with serve(*files) as url:
        info = screenshot(url, out)
    return matplotlib.image.imread(out)[..., :3], info, ocr(out)


@pytest.fixture(scope="module")
def blank(shots, blank_rrd) -> np.ndarray:
    """The blank-canvas screenshot, taken once for the module (each shot costs the viewer's start and a 9 s wait)."""
    return _shoot(shots, "blank", blank_rrd)[0]


def _real_errors(info: dict) -> list[str]:
    return info["pageErrors"] + [m for m in info["consoleErrors"] if not any(n in m for n in OFFLINE_NOISE)]


def test_trial_recording_renders_with_its_blueprint(run_dir, blank, shots):
    img, info, words = _shoot(shots, "trial01", run_dir / "results" / "recordings" / "trial01.rrd")
    assert not _real_errors(info), _real_errors(info)
    assert "error" not in info["text"].lower()
    var, var_blank = img[VIEW_3D].var(), blank[VIEW_3D].var()
    assert var > 5 * var_blank and var > 1e-3, (var, var_blank)
    assert "frame" in words
    # OCR of small canvas text is not perfect: the two big view titles must be
    # read; the tab titles are often truncated on screen and are not required
    assert "truth and methods" in words, words[:2000]
    assert words.count("angles (deg)") >= 2, words[:2000]  # hip and knee views


def test_gallery_is_a_real_capture(run_dir, tmp_path, shots):
    """The committed gallery image is what `make gallery` captures, up to rendering noise."""
    from matplotlib.testing.compare import compare_images

    from viewer_helpers import capture

    shot = shots / "gallery_trial01.png"
    info = capture(run_dir / "results", tmp_path / "gallery.rbl", shot)
    assert not _real_errors(info)
    assert "GOM" in ocr(shot)
    committed = ROOT / "docs" / "gallery" / "trial01_gom_dm.png"
    res = compare_images(str(committed), str(shot), tol=8.0, in_decorator=True)
    if res is not None:  # on a loaded machine the viewer may not have drawn every entity in 14 s: look again, later
        first = res["rms"]
        capture(run_dir / "results", tmp_path / "gallery.rbl", shot, wait_ms=45000)
        res = compare_images(str(committed), str(shot), tol=8.0, in_decorator=True)
        res = None if res is None else {**res, "rms_at_14_s": first}
    assert res is None, (
        f"docs/gallery/trial01_gom_dm.png no longer matches a capture of results/recordings/trial01.rrd ({res}). "
        "Expected if the seed, the config or a method changed that recording: then run `make gallery` and commit the new image."
    )


def test_real_data_recording_renders(run_dir, blank, shots):
    img, info, words = _shoot(shots, "subject01", run_dir / "results" / "realdata" / "subject01" / "recording.rrd")
    assert not _real_errors(info), _real_errors(info)
    assert img[VIEW_3D].var() > 5 * blank[VIEW_3D].var()
    assert "frame" in words and "markers and methods" in words and words.count("angles (deg)") >= 2, words[:2000]
