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


"""
BalanceLaw.step's numbers are those of the law before its cost was cut (issue 19, bench_hw).

Two laws of one model, one stepped by :meth:`chariot_model.balance.BalanceLaw.step`, the other
by the old step kept in test/reference_balance.py, fed the same random measurements and
commands (NaN and infinite ones among them, resets, with and without the counterweight and
the trim, stretches of stopping): every output and every state variable the same float, bit
for bit (signed zeros and NaN included).
"""

from __future__ import annotations

from dataclasses import astuple, replace
import math
from pathlib import Path
import random

import pytest
from reference_balance import reference_step

from chariot_gait.config import load_config
from chariot_model.balance import BalanceInput, BalanceLaw, pendulum_model, tucked_positions
from chariot_model.urdf import build_urdf

CONFIG = Path(__file__).resolve().parent.parent / 'config' / 'chariot3.yaml'
STATE = ('v_ref', 'omega_ref', 'accel_ref', 'position_error', 'heading_error', 'trim',
         'replans', '_tracked_for', '_tracked', '_off_for')


def bits(values: tuple) -> list[str]:
    """Return each value as ``float.hex`` (NaN as 'nan'; the torques' pair flattened)."""
    flat: list[float] = []
    for value in values:
        flat.extend(value if isinstance(value, tuple) else (value,))
    return ['nan' if math.isnan(v) else float(v).hex() for v in flat]


@pytest.mark.parametrize('changes', [{}, {'counterweight_max': 0.0, 'trim_gain': 0.0},
                                     {'accel_max': 5.0, 'jerk_max': 100.0, 'stop_jerk': 60.0}])
def test_step_gives_the_numbers_of_the_old_step(changes: dict) -> None:
    cfg = load_config(CONFIG)
    robot, modes = cfg.robot, cfg.modes
    model = pendulum_model(robot, build_urdf(robot),
                           tucked_positions(robot, modes.tuck_hip, modes.tuck_knee))
    params = replace(cfg.balance, **changes)
    law, old = BalanceLaw(robot, model, params), BalanceLaw(robot, model, params)
    rng = random.Random(19)
    saturated = rest = 0
    for k in range(6000):
        measured = BalanceInput(rng.gauss(0.0, 0.1), rng.gauss(0.0, 0.5),
                                (rng.gauss(0.0, 5.0), rng.gauss(0.0, 5.0)), rng.gauss(0.0, 0.02))
        if k % 500 == 17:
            measured = BalanceInput(math.nan, 0.0, (0.0, math.inf), 0.0)
        cmd_v = math.inf if k % 700 == 3 else rng.uniform(-3.0, 3.0)
        cmd_omega = rng.choice((0.0, -0.0, rng.uniform(-3.0, 3.0)))
        trim = rng.random() < 0.8
        stop = k % 1000 >= 700      # a stretch of stopping (to_leg_wheel's slow) in each 1000
        if k % 1500 == 0:
            law.reset()
            old.reset()
        got = law.step(measured, cmd_v, cmd_omega, trim, stop)
        want = reference_step(old, measured, cmd_v, cmd_omega, trim, stop)
        assert bits(astuple(got)) == bits(astuple(want)), (k, got, want)
        assert bits(tuple(getattr(law.stepper, n) for n in STATE)) == \
            bits(tuple(getattr(old.stepper, n) for n in STATE)), k
        saturated += got.saturated
        rest += stop and got.v_ref == 0.0 and got.accel_ref == 0.0
    assert saturated > 0        # the torque limit was met too
    assert rest > 0             # and a stop ended at rest


def test_copy_steps_apart_from_the_law() -> None:
    """``BalanceStep.copy``: the same state, stepped without touching the law's own."""
    cfg = load_config(CONFIG)
    robot, modes = cfg.robot, cfg.modes
    model = pendulum_model(robot, build_urdf(robot),
                           tucked_positions(robot, modes.tuck_hip, modes.tuck_knee))
    law = BalanceLaw(robot, model, cfg.balance)
    for _ in range(300):
        law.step(BalanceInput(0.01, 0.0, (3.0, 3.0), 0.0), 1.0, 0.2)
    before = tuple(getattr(law.stepper, n) for n in STATE)
    probe = law.stepper.copy()
    assert tuple(getattr(probe, n) for n in STATE) == before
    for _ in range(100):
        probe.step(BalanceInput(0.0, 0.0, (0.0, 0.0), 0.0), 0.0, 0.0, False)
    assert tuple(getattr(law.stepper, n) for n in STATE) == before
    assert probe.v_ref != before[0]
