"""Offscreen rendering of rollouts to mp4 (set MUJOCO_GL=egl without a display)."""

from __future__ import annotations

import os
import pathlib

os.environ.setdefault("MUJOCO_GL", "egl")

import imageio.v2 as imageio  # noqa: E402
import numpy as np  # noqa: E402


class VideoRecorder:
  """Collects frames from one camera of a composer environment and writes an mp4.

  Args:
    camera: a camera name of the arena ("front", "side", "top").
    width, height: frame size in pixels (multiples of 16 encode best).
    fps: frame rate of the video; frames are taken every ``control_fps / fps``
      control steps.
    control_fps: the environment's control rate (50 Hz).
  """

  def __init__(self, camera="side", width=480, height=352, fps=25, control_fps=50):
    if fps <= 0 or control_fps % fps:
      raise ValueError(f"fps must divide the control rate {control_fps}, got {fps}")
    if width <= 0 or height <= 0:
      raise ValueError(f"width and height must be positive, got {width}x{height}")
    self.camera, self.width, self.height, self.fps = camera, width, height, fps
    self._every = control_fps // fps
    self._count = 0
    self.frames = []

  def observe(self, physics):
    """Call once per control step; keeps every n-th frame."""
    if self._count % self._every == 0:
      self.frames.append(physics.render(height=self.height, width=self.width,
                                        camera_id=self.camera))
    self._count += 1

  def save(self, path):
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".partial" + path.suffix)
    with imageio.get_writer(tmp, fps=self.fps, codec="libx264", quality=7,
                            macro_block_size=16) as writer:
      for frame in self.frames:
        writer.append_data(frame)
    os.replace(tmp, path)  # A killed run leaves no half-written video behind.
    return path

  def save_strip(self, path, count=6, seconds=None):
    """Writes ``count`` frames side by side as one image (PNG), evenly spaced
    from the first frame to the one at ``seconds`` into the episode (default:
    the last frame); returns the path."""
    if count < 1:
      raise ValueError(f"a strip needs at least one frame, got {count}")
    if not self.frames:
      raise ValueError("no frames recorded")
    last = len(self.frames) - 1
    if seconds is not None:
      last = min(last, int(round(seconds * self.fps)))
    picks = np.linspace(0, last, count).round().astype(int)
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".partial" + path.suffix)
    imageio.imwrite(tmp, np.concatenate([self.frames[k] for k in picks], axis=1), format="png")
    os.replace(tmp, path)
    return path
