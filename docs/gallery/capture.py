"""Capture the README gallery from the real Rerun web viewer (make gallery; run from the project root).

docs/gallery/trial01_gom_dm.png: trial01 with the gallery blueprint (truth, GOM
and DM in 3D, DM's joint dislocations in magenta).
docs/gallery/subject01_gom.png: the real-data recording (subject01's walk, both
legs, by GOM) with its default blueprint.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))  # the viewer helpers the browser test uses

from viewer_helpers import capture, screenshot, serve  # noqa: E402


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
