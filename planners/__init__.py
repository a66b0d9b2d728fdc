"""Motion planners compared against the operator: Bug1, OMPL's RRT and PRM, the optimum.

This package is installed with cspace-assist; its planners are built in the planners issue.
"""

__all__: list[str] = []
