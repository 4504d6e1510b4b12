"""Training, evaluation and rendering of the grasp suite's policies."""

import os
import warnings

# Offscreen rendering where no display is named: dm_control would otherwise
# try GLFW and warn on every command that loads it.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
  os.environ["MUJOCO_GL"] = "egl"

# dm_control's composer sets every DeprecationWarning to "always" as it is
# imported; TorchRL then warns, once per class at its own import, that its
# deprecated weight updaters exist. The suite uses none of them, so the filter
# goes in after dm_control's and those lines do not precede every command's output.
from dm_control import composer  # noqa: E402,F401  pylint: disable=wrong-import-position

warnings.filterwarnings("ignore", message=r"Creating \w+ which inherits from WeightUpdaterBase",
                        category=DeprecationWarning)
