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


"""What the bridge knows of each joint board, and its health report (ROS-free)."""

from __future__ import annotations

from dataclasses import dataclass
import math

from chariot_hw.protocol import Feedback

OK, WARN, ERROR = 0, 1, 2        # the levels of diagnostic_msgs/DiagnosticStatus
HEARTBEAT_MISSED_PERIODS = 3.0   # heartbeats older than this many periods: WARN


@dataclass(frozen=True)
class BoardReport:
    """Health of one board as published on /diagnostics."""

    name: str
    board_id: int
    level: int
    message: str
    feedback_frames: int
    heartbeat_frames: int
    feedback_rate: float          # [Hz] since the last report
    malformed: int
    missed_cycles: int
    lost: bool
    jumps: int
    fault_bits: str


def fault_bits(fb: Feedback | None) -> str:
    """Return the fault bits of a feedback frame as ``watchdog+driver+encoder`` text."""
    if fb is None:
        return ''
    bits = [name for name, on in (('watchdog', fb.watchdog_tripped),
                                  ('driver', fb.driver_fault),
                                  ('encoder', fb.encoder_fault)) if on]
    return '+'.join(bits)


# What a board's report is made of, captured by the cycle as one tuple (cheap):
# feedback_frames, heartbeat_frames, heartbeat_t, rate, malformed, missed, lost, jumps, fault,
# raw signals of the last feedback frame.
BoardState = tuple[int, int, float, float, int, int, bool, int, str, tuple[int, ...] | None]


def board_level(state: BoardState, now: float, heartbeat_period: float) -> int:
    """
    Level of a board from its state captured at ``now``, without building its report.

    ERROR with a fault or lost, WARN with malformed frames or a missed heartbeat, else OK
    (the snapshot's overall level, every cycle; :func:`board_report` says why).
    """
    if state[8] or state[6]:                      # fault, lost
        return ERROR
    if state[4] or now - state[2] > HEARTBEAT_MISSED_PERIODS * heartbeat_period:
        return WARN                               # malformed, heartbeat age
    return OK


def board_report(name: str, board_id: int, state: BoardState, now: float,
                 heartbeat_period: float) -> BoardReport:
    """Health of a board from its state captured at ``now`` (:meth:`Board.capture`)."""
    (feedback_frames, heartbeat_frames, heartbeat_t, rate, malformed, missed, lost, jumps,
     fault, feedback_raw) = state
    level = board_level(state, now, heartbeat_period)
    if level == ERROR:
        message = fault or 'lost'
    elif level == WARN:
        message = (f'{malformed} malformed frames' if malformed else
                   f'no heartbeat for {now - heartbeat_t:.2f} s')
    else:
        message = 'ok'
    feedback = None if feedback_raw is None else Feedback.from_raw(feedback_raw)
    return BoardReport(
        name=name, board_id=board_id, level=level, message=message,
        feedback_frames=feedback_frames, heartbeat_frames=heartbeat_frames, feedback_rate=rate,
        malformed=malformed, missed_cycles=missed, lost=lost, jumps=jumps,
        fault_bits=fault_bits(feedback))


@dataclass
class Board:
    """One joint board: its frames, liveness and first fault (the control thread's view)."""

    name: str
    board_id: int
    joints: list[int]            # indices into the controller's joints
    command_id: int = 0          # arbitration ID of its command frame
    enable_mask: int = 0         # enable bits of its joints
    feedback_frames: int = 0
    heartbeat_frames: int = 0
    heartbeat_t: float = -math.inf
    fresh: bool = False          # feedback since the last cycle
    expect: bool = False         # a command went out last cycle
    missed: int = 0
    lost: bool = False
    malformed: int = 0
    jumps: int = 0
    feedback_raw: tuple[int, ...] | None = None   # raw signals of the last feedback frame
    faulted: bool = False        # a fault bit set in the last feedback frame
    reported_frames: int = 0
    reported_t: float = 0.0
    rate: float = 0.0
    fault: str = ''
    sent_counters: tuple[int, int] = (-1, -1)   # counters of its last two commands sent
    sent_times: tuple[float, float] = (-math.inf, -math.inf)   # [s] when they were sent
    answered: int = -1           # the counter echoed by the last feedback taken
    answered_t: float = -math.inf   # [s] when the command it answers was sent

    def answers(self, echo: int) -> bool:
        """
        Tell whether feedback echoing ``echo`` answers a command not yet answered; take it.

        A board answers each valid command once: the newest one sent, or the one before it
        while neither was answered (an answer one cycle late).  Anything else (a replayed or
        spoofed frame, a second answer) is not the board's answer and must not move the
        joints: the 16-bit counts are unwrapped frame by frame, so a few foreign frames
        between two answers could shift a joint by whole revolutions of counts.

        ``answered_t`` becomes the send time of the command answered: the board reads its
        encoders as the command arrives, so that is when the counts were sampled, however
        late the host reads the frame.
        """
        before, last = self.sent_counters
        answered = self.answered
        if echo == last and answered != last:
            self.answered, self.answered_t = echo, self.sent_times[1]
            return True
        if echo == before and answered != before and answered != last:
            self.answered, self.answered_t = echo, self.sent_times[0]
            return True
        return False
    trusted: bool = True         # its feedback is still trusted with its fault
    # isolation (chariot_hw.faults, docs/hardware.md "Board isolation")
    isolated: bool = False       # its joints off or damped, the rest of the robot holds
    off: bool = False            # the safe state disables its drivers (zero torque)
    clear_pending: bool = False  # isolated with a latched driver / encoder bit: to clear
    enabled_sent: bool = False   # its last command went out with the drivers enabled
    repeats: int = 0             # consecutive frames equal to the one before, enabled
    miss_rate: float = 0.0       # fraction of cycles without a valid frame (moving average)
    malformed_run: int = 0       # malformed frames since its last valid one
    suspect: bool = False        # this cycle: a malformed or repeated frame, or a jump
    frames_cycle: int = 0        # valid feedback frames this cycle
    healthy: int = 0             # consecutive healthy cycles (fresh, intact, new, no faults)

    @property
    def feedback(self) -> Feedback | None:
        """Return the last feedback frame (None before the first)."""
        return None if self.feedback_raw is None else Feedback.from_raw(self.feedback_raw)

    def clear_fault(self) -> None:
        """Forget liveness, the latched fault and the isolation (activation, reset)."""
        self.missed, self.lost, self.fault, self.expect = 0, False, '', False
        self.trusted, self.isolated, self.repeats, self.miss_rate = True, False, 0, 0.0
        self.off = self.clear_pending = False
        self.malformed_run = 0

    def capture(self, now: float, diagnostics_period: float) -> BoardState:
        """
        Update the feedback rate (over at least half a diagnostics period) and capture the state.

        Called once per cycle, so the rate's windows do not depend on how often the reports are
        read; :func:`board_report` makes the report of the state when it is read.
        """
        dt = now - self.reported_t
        if dt >= 0.5 * diagnostics_period or self.reported_t == 0.0:
            if dt > 0.0:
                self.rate = (self.feedback_frames - self.reported_frames) / dt
            self.reported_frames, self.reported_t = self.feedback_frames, now
        return (self.feedback_frames, self.heartbeat_frames, self.heartbeat_t, self.rate,
                self.malformed, self.missed, self.lost, self.jumps, self.fault, self.feedback_raw)

    def report(self, now: float, diagnostics_period: float,
               heartbeat_period: float) -> BoardReport:
        """Health of the board now (the feedback rate since the previous report)."""
        return board_report(self.name, self.board_id, self.capture(now, diagnostics_period), now,
                            heartbeat_period)
