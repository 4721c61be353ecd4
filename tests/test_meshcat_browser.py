"""The Meshcat recording as a person sees it: opened in headless Chromium (SwiftShader's
WebGL), screenshotted early and late in the animation."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread, imsave

from drake_acrobot import default_params
from drake_acrobot.chains import reference_chain
from drake_acrobot.render import save_meshcat_html

CHROMIUM = next((shutil.which(name) for name in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(name)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (Debian: "
                                "apt-get install chromium; .ci/run installs it)")
WIDTH, HEIGHT = 800, 600


def screenshot(html, png, profile, milliseconds, attempts=3, timeout=60, browser=None):
    """Chromium's view of ``html`` after ``milliseconds`` of (virtual) time, each call in a
    fresh profile under ``profile``. Headless Chromium now and then hangs in a screenshot
    (CI: a late shot 120 s, twice in a row, while the hung attempt's renderer and GPU
    processes lived on): a hung browser is killed with its whole process group and started
    again, up to ``attempts`` times; what it shows is still checked."""
    for attempt in range(attempts):
        process = subprocess.Popen(
            [browser or CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--enable-unsafe-swiftshader",
             f"--user-data-dir={profile / f'{png.stem}-{attempt}'}",
             f"--window-size={WIDTH},{HEIGHT}", f"--virtual-time-budget={milliseconds}",
             f"--screenshot={png}", html.as_uri()],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        try:
            _, stderr = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            warnings.warn(f"headless Chromium hung {timeout} s on {png.name}, attempt "
                          f"{attempt + 1} of {attempts}", stacklevel=2)
            kill_group(process)
            process.communicate()
            if attempt == attempts - 1:
                raise
            continue
        kill_group(process)  # no helper process outlives its browser
        assert process.returncode == 0, stderr.decode(errors="replace")[-2000:]
        break
    return imread(png)[:, :, :3]


def kill_group(process):
    """SIGKILL to every process of ``process``'s group (its own session), if any is left."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)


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
    x[:, 0] = np.pi * np.minimum(t / (0.6 * T), 1.0)  # hanging to upright, straight, held
    html = tmp_path / "meshcat.html"
    save_meshcat_html(params, t, x, html)
    early = screenshot(html, tmp_path / "early.png", tmp_path / "profile", 100)
    # upright and still playing: every CI hang was a shot taken after the animation ended
    late = screenshot(html, tmp_path / "late.png", tmp_path / "profile", int(0.9 * T * 1000))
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


FAKE_BROWSER = """#!{python}
import shutil, subprocess, sys, time
args = dict(a[2:].split("=", 1) for a in sys.argv[1:] if "=" in a)
if args["user-data-dir"].endswith("-0"):  # the first attempt hangs, with a helper process
    helper = subprocess.Popen(["sleep", "300"])
    open(args["user-data-dir"] + ".helper", "w").write(str(helper.pid))
    time.sleep(300)
shutil.copy(args["user-data-dir"].rsplit("/", 2)[0] + "/white.png", args["screenshot"])
"""


def test_a_hung_browser_is_killed_with_its_helpers_and_started_again(tmp_path):
    fake = tmp_path / "browser"
    fake.write_text(FAKE_BROWSER.format(python=sys.executable))
    fake.chmod(0o755)
    profile = tmp_path / "profile"
    profile.mkdir()
    imsave(tmp_path / "white.png", np.ones((4, 4, 3)))  # what the fake "shows", made here
    with pytest.warns(UserWarning, match="hung 2 s on shot.png, attempt 1 of 3"):
        image = screenshot(tmp_path / "page.html", tmp_path / "shot.png", profile, 100,
                           timeout=2, browser=str(fake))
    assert image.shape == (4, 4, 3)
    helper = int((profile / "shot-0.helper").read_text())
    deadline = time.monotonic() + 10.0  # SIGKILL is delivered, not waited for: poll, not sleep
    while alive(helper) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not alive(helper), "the hung browser's helper process lives on"


def alive(pid):
    """Whether process ``pid`` runs (a zombie, killed and not yet reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return not stat.exists() or stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
