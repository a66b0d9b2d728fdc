"""The operators: the session that owns every rule of teleoperation, and simulated operators.

Imports the core and `planners`, never matplotlib: the same session runs under the figure, in
the bench and in tests.
"""

from .session import MODES, Move, OperatorSession
from .simulated import cspace_operator, wspace_operator

__all__ = ["MODES", "Move", "OperatorSession", "cspace_operator", "wspace_operator"]
