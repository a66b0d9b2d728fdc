"""The status line: what the session's state says to the operator, field by field."""

from __future__ import annotations

from ..core.torus import TWO_PI
from .session import OperatorSession

__all__ = ["status_fields"]


def status_fields(session: OperatorSession, shown: tuple[int, int], *, in_trial: bool,
                  time_left: float | None, message: str) -> list[str]:
    """Return the status line's fields: mode, time, length, refused moves, and the rest.

    Three links or more: the angles the slice of ``shown`` joints does not show (and the
    tip's orientation in tip mode); among moving obstacles the world's time and what
    threatens the arm; with incomplete information how much of C-space is known; the trial's
    ``time_left``; REACHED; the ``message``.
    """
    s = session
    fields = [f"mode {s.mode}" + (" +assist" if s.assist else "") + (
                  " +evade" if s.evade else ""),
              f"time {s.elapsed:6.1f} s", f"length {s.path_length:7.3f} rad",
              f"refused {s.moves_refused}"]
    if s.scene.arm.dof >= 3:  # the angles the C-space slice does not show
        q = s.config
        hidden = " ".join(f"θ{k + 1} {q[k] % TWO_PI:4.2f}" for k in range(len(q))
                          if k not in shown)
        fields.append(hidden + (f" φ {q.sum() % TWO_PI:4.2f}" if s.mode == "tip" else ""))
    if s.scene.moving:  # the world's time, and what threatens the arm where it stands
        threat = s.threat() if s.struck is None else None
        fields.append(f"world {s.elapsed:5.1f} s" + (" PAUSED" if s.paused else "") + (
            f" | WARNING {threat.message}" if threat is not None else "") + (
            f" | STRUCK by {s.struck.name}" + ("" if in_trial else " (r starts over)")
            if s.struck is not None else ""))
    if s.scene.information.model != "complete":
        fields.append(f"known {100 * s.known.known_fraction:4.1f}%")
    if time_left is not None:
        fields.append(f"{max(time_left, 0.0):.0f} s left")
    if s.reached:
        fields.append("REACHED")
    if message:
        fields.append(message)
    return fields
