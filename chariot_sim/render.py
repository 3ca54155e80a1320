# Copyright 2026 Chariot contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""A picture of the simulated robot (PyBullet's TinyRenderer, no display needed)."""

from __future__ import annotations

from typing import Any

import numpy as np


def render(p: Any, cid: int, body: int, width: int = 640, height: int = 480) -> Any:
    """Return an RGB image (height x width x 3, uint8) of ``body`` in PyBullet client ``cid``."""
    pos, _ = p.getBasePositionAndOrientation(body, physicsClientId=cid)
    view = p.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=pos, distance=2.6,
                                               yaw=35.0, pitch=-30.0, roll=0.0,
                                               upAxisIndex=2, physicsClientId=cid)
    proj = p.computeProjectionMatrixFOV(fov=50.0, aspect=width / height, nearVal=0.05,
                                        farVal=30.0, physicsClientId=cid)
    img = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER,
                           physicsClientId=cid)
    rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))
    return rgba[:, :, :3]
