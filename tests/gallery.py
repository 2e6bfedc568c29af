"""Capture the README gallery from the real Rerun web viewer (make gallery).

docs/gallery/trial01_gom_dm.png: trial01 with the gallery blueprint (truth, GOM
and DM in 3D, DM's joint dislocations in magenta).
docs/gallery/subject01_gom.png: the real-data recording (subject01's walk, both
legs, by GOM) with its default blueprint. Run from the project root.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bonepose.io.results import read_poses  # noqa: E402
from bonepose.recording import save_gallery_blueprint  # noqa: E402
from viewer_helpers import screenshot, serve  # noqa: E402

ROOT = HERE.parent


def capture(results: Path, bp: Path, out: Path) -> dict:
    """Screenshot trial01 of a workflow's ``results`` with the gallery blueprint."""
    truth, _, _ = read_poses(results / "truth" / "poses.parquet")
    save_gallery_blueprint(bp, look_target=truth.p.reshape(-1, 3).mean(axis=0))
    with serve(results / "recordings" / "trial01.rrd", bp) as url:
        return screenshot(url, out, wait_ms=14000)


def main() -> None:
    out = ROOT / "docs" / "gallery"
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        bp = Path(tmp) / "gallery.rbl"
        capture(ROOT / "results", bp, out / "trial01_gom_dm.png")
    with serve(ROOT / "results" / "realdata" / "subject01" / "recording.rrd") as url:
        screenshot(url, out / "subject01_gom.png")
    print(f"wrote {out / 'trial01_gom_dm.png'} and {out / 'subject01_gom.png'}")


if __name__ == "__main__":
    main()
