"""A headless-browser screenshot of the HTML report: the page renders offline in Chromium and
is not blank. Skipped (not failed) where no Chromium/Chrome is installed."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

_BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome", "headless_shell")


def _browser() -> str | None:
    for name in _BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    return None


@pytest.mark.skipif(_browser() is None, reason="no Chromium or Chrome on PATH")
def test_headless_screenshot_is_not_blank(built_report, tmp_path):
    from matplotlib.image import imread

    shot = tmp_path / "report.png"
    command = [
        _browser(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--hide-scrollbars",
        "--no-first-run",
        "--disable-extensions",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--window-size=1200,2400",
        f"--screenshot={shot}",
        built_report.html.resolve().as_uri(),
    ]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=50)
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert shot.is_file() and shot.stat().st_size > 20_000
    image = imread(str(shot))
    assert image.shape[0] == 2400 and image.shape[1] == 1200
    pixels = image[..., :3].reshape(-1, 3)
    # Text, tables and figures: a good share of the page is not background white, and there are
    # many distinct colours (a page that failed to render is uniform).
    assert np.mean(pixels.min(axis=1) < 0.9) > 0.03
    assert len(np.unique((pixels * 255).astype(np.uint8), axis=0)) > 50
