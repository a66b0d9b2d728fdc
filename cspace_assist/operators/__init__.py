"""The operators: the session, the console and the simulated operators.

The session holds every rule of teleoperation, the console every decision of an interface.

Imports the core and `planners`, never matplotlib: the same session and console run under the
figure, in the bench, for simulated participants and in tests.
"""

from .console import Console, TrialLock
from .moves import Move
from .session import OperatorSession
from .simulated import cspace_operator
from .simulated_wspace import wspace_operator

__all__ = ["Console", "Move", "OperatorSession", "TrialLock", "cspace_operator",
           "wspace_operator"]
