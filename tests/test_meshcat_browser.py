"""The Meshcat recording as a person sees it: opened in headless Chromium (SwiftShader's
WebGL), screenshotted early and late in the animation."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
from matplotlib.image import imread

from drake_acrobot import default_params
from drake_acrobot.chains import reference_chain
from drake_acrobot.render import save_meshcat_html

CHROMIUM = next((shutil.which(name) for name in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(name)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (Debian: "
                                "apt-get install chromium; .ci/run installs it)")
WIDTH, HEIGHT = 800, 600


def screenshot(html, png, profile, milliseconds):
    """Chromium's view of ``html`` after ``milliseconds`` of (virtual) time, each call in a
    fresh profile under ``profile``; a browser that hangs (seen once in CI, with one profile
    for both shots) is started once more in another, and what it shows is still checked."""
    for attempt in range(2):
        try:
            subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                            "--disable-quic", "--no-first-run", "--disable-background-networking",
                            "--disable-component-update", "--disable-sync",
                            "--enable-unsafe-swiftshader",
                            f"--user-data-dir={profile / f'{png.stem}-{attempt}'}",
                            f"--window-size={WIDTH},{HEIGHT}",
                            f"--virtual-time-budget={milliseconds}", f"--screenshot={png}",
                            html.as_uri()], check=True, capture_output=True, timeout=120)
            break
        except subprocess.TimeoutExpired:
            if attempt == 1:
                raise
    return imread(png)[:, :, :3]


def masses(image):
    """Pixel (row, column) coordinates of the red mass spheres."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return np.argwhere((r > 0.55) & (g < 0.35) & (b < 0.35))


def chain(image):
    """Pixels of the chain: its red masses and its blue links."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return np.argwhere(((r > 0.55) & (g < 0.35) & (b < 0.35)) | ((b > 0.5) & (r < 0.35)))


@pytest.mark.parametrize("name", ["acrobot_2link", "chain_5link"])
def test_the_chain_is_in_view_and_swings_up(tmp_path, name):
    params = reference_chain(name) if name != "acrobot_2link" else default_params(2)
    n, T = params.n_links, 3.0
    t = np.linspace(0.0, T, 91)
    x = np.zeros((len(t), 2 * n))
    x[:, 0] = np.pi * t / T  # hanging to upright, straight
    html = tmp_path / "meshcat.html"
    save_meshcat_html(params, t, x, html)
    early = screenshot(html, tmp_path / "early.png", tmp_path / "profile", 100)
    late = screenshot(html, tmp_path / "late.png", tmp_path / "profile", int(T * 1000) + 1500)
    for image in (early, late):
        pixels = chain(image)
        assert len(pixels) > 200, "the chain is not drawn"
        top, left = pixels.min(axis=0)
        bottom, right = pixels.max(axis=0)
        assert top > 25 and left > 5 and bottom < HEIGHT - 5 and right < WIDTH - 5, \
            f"the chain touches the edge of the view: rows {top}-{bottom}, columns {left}-{right}"
    low, high = masses(early), masses(late)
    assert len(low) > 20 and len(high) > 20
    assert low[:, 0].mean() > HEIGHT / 2 + 20  # hanging: the masses below the shoulder
    assert high[:, 0].mean() < HEIGHT / 2 - 20  # upright: above it, all of them in view
    assert high[:, 0].min() > 25  # the top mass is not cut off
