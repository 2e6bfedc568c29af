"""Serve a recording with the rerun binary on 127.0.0.1 and screenshot the web viewer."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import time
import urllib.parse
import urllib.request
from collections.abc import Iterator
from pathlib import Path

from helpers import free_port, stop_group

HERE = Path(__file__).resolve().parent

BROWSER_DIR = HERE / "browser"


def rerun_binary() -> Path:
    """The wheel's real viewer binary (the `rerun` on PATH is a Python wrapper)."""
    import rerun_cli

    return Path(rerun_cli.__file__).with_name("rerun")


def browser_missing() -> str | None:
    """Why the browser test cannot run here, or None."""
    if not Path(os.environ.get("CHROMIUM", "/usr/bin/chromium")).exists():
        return "Debian's chromium is not installed (make browser-env)"
    if not (BROWSER_DIR / "node_modules" / "playwright-core").is_dir():
        return "playwright-core is not installed (make browser-env)"
    if shutil.which("node") is None:
        return "node is not on PATH"
    return None


@contextlib.contextmanager
def serve(*files: Path) -> Iterator[str]:
    """Serve recordings (and blueprints) with the web viewer; yield its URL; stop the server by PID."""
    web, grpc = free_port(), free_port()
    proc = subprocess.Popen(
        [
            str(rerun_binary()),
            "--serve-web",
            "--bind",
            "127.0.0.1",
            "--web-viewer-port",
            str(web),
            "--port",
            str(grpc),
            *map(str, files),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=1).read(64)
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(
                        f"rerun web viewer did not start: {proc.stderr.read().decode()[-1000:] if proc.stderr else ''}"
                    ) from None
                time.sleep(0.2)
        source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
        yield f"http://127.0.0.1:{web}/?url={source}"
    finally:
        stop_group(proc, timeout=10)


def screenshot(url: str, out: Path, wait_ms: int = 9000) -> dict:
    out.parent.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(
        ["node", str(BROWSER_DIR / "screenshot.mjs"), url, str(out), str(wait_ms)],
        cwd=BROWSER_DIR,
        capture_output=True,
        text=True,
        timeout=180,
    )
    if r.returncode:
        raise RuntimeError(f"screenshot failed: {r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def ocr(png: Path) -> str:
    """Words tesseract reads in a screenshot (the viewer draws its text on a canvas)."""
    r = subprocess.run(
        ["tesseract", str(png), "-", "--psm", "11"],
        capture_output=True,
        text=True,
        encoding="utf-8",
        errors="replace",
        timeout=120,
    )
    return r.stdout


if __name__ == "__main__":  # manual use: python tests/viewer_helpers.py FILE.rrd OUT.png
    with serve(*map(Path, sys.argv[1:-1])) as u:
        print(screenshot(u, Path(sys.argv[-1])))


def capture(results: Path, bp: Path, out: Path, wait_ms: int = 14000) -> dict:
    """Screenshot trial01 of a workflow's ``results`` with the gallery blueprint, ``wait_ms`` after the page loads."""
    from bonepose.io.poses import read_poses
    from bonepose.viz.recording import save_gallery_blueprint

    truth, _, _ = read_poses(results / "truth" / "poses.parquet")
    save_gallery_blueprint(bp, look_target=truth.p.reshape(-1, 3).mean(axis=0))
    with serve(results / "recordings" / "trial01.rrd", bp) as url:
        return screenshot(url, out, wait_ms=wait_ms)
