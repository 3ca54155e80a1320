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


"""Tests of chariot_sim.profiles: CSV parsing and the builtin command profiles."""

import math
from pathlib import Path

import pytest

from chariot_sim.profiles import CommandProfile, load_profile, ProfileError, Segment


def write(tmp_path: Path, text: str) -> Path:
    """Write ``text`` to a CSV file in ``tmp_path``."""
    path = tmp_path / 'profile.csv'
    path.write_text(text, encoding='utf-8')
    return path


def test_csv_good_file(tmp_path: Path) -> None:
    """A well-formed file gives piecewise-constant commands and last t + 10 s duration."""
    path = write(tmp_path, 't,v,omega\n0,0.2,0\n5,0.1,-0.1\n8.5,0,0.2\n')
    profile = CommandProfile.from_csv(path)
    assert profile.segments == (Segment(0.0, 0.2, 0.0), Segment(5.0, 0.1, -0.1),
                                Segment(8.5, 0.0, 0.2))
    assert profile.default_duration == pytest.approx(18.5)
    assert profile.command_at(0.0) == (0.2, 0.0)
    assert profile.command_at(4.99) == (0.2, 0.0)
    assert profile.command_at(5.0) == (0.1, -0.1)
    assert profile.command_at(100.0) == (0.0, 0.2)


def test_csv_first_row_after_zero_means_standing(tmp_path: Path) -> None:
    """Before the first row the command is zero."""
    profile = CommandProfile.from_csv(write(tmp_path, 't,v,omega\n2,0.2,0\n'))
    assert profile.command_at(1.0) == (0.0, 0.0)
    assert profile.command_at(2.0) == (0.2, 0.0)


def test_boundary_hit_by_rounded_cycle_time() -> None:
    """A boundary at 0.3 s is found at 10 * 0.03 even when the float lands just below it."""
    profile = CommandProfile('p', (Segment(0.0, 0.1, 0.0), Segment(0.3, 0.2, 0.0)), 1.0)
    assert profile.command_at(0.3 - 1e-12) == (0.2, 0.0)
    assert profile.command_at(0.29) == (0.1, 0.0)


def test_csv_missing_file(tmp_path: Path) -> None:
    """A missing file names the file."""
    with pytest.raises(ProfileError, match='cannot read profile'):
        CommandProfile.from_csv(tmp_path / 'nope.csv')


@pytest.mark.parametrize('text, message', [
    ('time,v,omega\n0,0.1,0\n', 'header must be t,v,omega'),
    ('t,v\n0,0.1\n', 'header must be t,v,omega'),
    ('', 'empty'),
    ('t,v,omega\n', 'no command rows'),
    ('t,v,omega\n0,fast,0\n', 'v is not a number'),
    ('t,v,omega\n0,0.1\n', 'expected 3 values'),
    ('t,v,omega\n0,0.1,0\n0,0.2,0\n', 'strictly increasing'),
    ('t,v,omega\n1,0.1,0\n0.5,0.2,0\n', 'strictly increasing'),
    ('t,v,omega\n-1,0.1,0\n', 't must be >= 0'),
    ('t,v,omega\n0,nan,0\n', 'v is not finite'),
    ('t,v,omega\n0,0.1,inf\n', 'omega is not finite'),
])
def test_csv_malformed(tmp_path: Path, text: str, message: str) -> None:
    """Every malformed file raises ProfileError naming the problem on one line."""
    with pytest.raises(ProfileError, match=message) as info:
        CommandProfile.from_csv(write(tmp_path, text))
    assert '\n' not in str(info.value)


def test_fig7_values() -> None:
    """paper-fig7: 0.25 m/s straight, then 0.10 m/s at -10 deg/s from 10 s; 20 s default."""
    profile = CommandProfile.builtin('paper-fig7')
    assert profile.default_duration == 20.0
    assert profile.command_at(0.0) == (0.25, 0.0)
    assert profile.command_at(9.99) == (0.25, 0.0)
    v, omega = profile.command_at(10.0)
    assert v == 0.10
    assert omega == pytest.approx(math.radians(-10.0))
    assert profile.command_at(19.9) == (v, omega)


def test_fig9_values() -> None:
    """paper-fig9 follows the documented sequence, including the 0.12 -> 0.06 m/s ramp."""
    profile = CommandProfile.builtin('paper-fig9')
    assert profile.default_duration == 40.0
    assert profile.command_at(2.0) == (0.12, 0.0)
    v, omega = profile.command_at(7.0)
    assert v == 0.0 and omega > 0.0                      # turn left in place
    assert profile.command_at(12.0) == (0.12, 0.0)
    v, omega = profile.command_at(20.0)
    assert v == 0.12 and omega < 0.0                     # curve right
    assert profile.command_at(26.0) == (0.12, 0.0)
    ramp = [profile.command_at(28.0 + 0.5 * k + 0.25) for k in range(10)]
    speeds = [v for v, _ in ramp]
    assert speeds[0] == pytest.approx(0.12)
    assert all(b < a for a, b in zip(speeds[:-1], speeds[1:], strict=True))   # small steps down
    assert all(omega > 0.0 for _, omega in ramp)         # curve left
    assert profile.command_at(35.0) == (0.06, 0.0)
    for v, omega in [profile.command_at(t) for t in range(40)]:
        assert 0.0 <= v <= 0.25
        assert abs(math.degrees(omega)) <= 15.0


def test_unknown_builtin() -> None:
    """An unknown name is a ProfileError listing the builtins."""
    with pytest.raises(ProfileError, match='paper-fig7'):
        load_profile('paper-fig8')


def test_load_profile_reads_csv(tmp_path: Path) -> None:
    """load_profile reads a path as CSV."""
    path = write(tmp_path, 't,v,omega\n0,0.15,0.05\n')
    assert load_profile(str(path)).command_at(3.0) == (0.15, 0.05)


def test_windows_clip_to_end() -> None:
    """Windows cover the segments up to the run end."""
    profile = CommandProfile.builtin('paper-fig7')
    windows = profile.windows(15.0)
    assert [(a, b) for a, b, _ in windows] == [(0.0, 10.0), (10.0, 15.0)]
    assert profile.windows(5.0)[0][:2] == (0.0, 5.0) and len(profile.windows(5.0)) == 1
