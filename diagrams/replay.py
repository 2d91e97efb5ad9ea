"""Meshcat for runs: a localhost server, recordings, and the self-contained HTML replay."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams

REPLAY_FPS = 30.0


def make_meshcat(camera_W: tuple = (-0.5, -0.9, 3.0), target_W: tuple = (0.25, 0.5, 0.5)
                 ) -> Meshcat:
    """A Meshcat server that listens on localhost only (ARCHITECTURE §9), its camera looking
    from ``camera_W`` at ``target_W`` (world frame, m)."""
    meshcat = Meshcat(MeshcatParams(host="localhost"))
    meshcat.SetCameraPose(np.asarray(camera_W, float), np.asarray(target_W, float))
    return meshcat


def start_recording(meshcat: Meshcat, *, live: bool) -> None:
    """Starts recording every transform and property Meshcat is sent.

    ``live`` False keeps the browser view still during the run (faster); the recording
    still holds every frame.
    """
    meshcat.StartRecording(frames_per_second=REPLAY_FPS, set_visualizations_while_recording=live)


def save_replay(meshcat: Meshcat, path: Path) -> Path:
    """Stops the recording, publishes it as Meshcat's animation and writes the HTML file.

    The HTML is Meshcat's ``StaticHtml()``: one self-contained file (scene, meshes, textures
    and the animation) that opens offline in any browser with WebGL.
    """
    meshcat.StopRecording()
    meshcat.PublishRecording()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml())
    return path


CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
)


def screenshot_replay(
    html: Path, png: Path, *, size: tuple[int, int] = (800, 600), budget_ms: int = 8000
) -> Path:
    """Renders a replay in headless Chromium (SwiftShader WebGL, offline) to a PNG.

    Raises RuntimeError naming the install command when Chromium is missing.
    """
    import shutil
    import subprocess
    import tempfile

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise RuntimeError("chromium not found: run `apt-get install -y chromium` (as root)")
    with tempfile.TemporaryDirectory() as profile:
        command = [
            chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
            f"--virtual-time-budget={budget_ms}", f"--window-size={size[0]},{size[1]}",
            f"--screenshot={png}", f"file://{Path(html).resolve()}",
        ]
        subprocess.run(command, check=True, capture_output=True, timeout=120)
    if not Path(png).is_file():
        raise RuntimeError(f"chromium wrote no screenshot for {html}")
    return Path(png)
