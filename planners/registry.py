"""The planner registry: one record per planner, read by everything that lists or runs one.

A record gives the planner's name, family, one-line description, the arms it takes (numbers
of joints), its options with their types and defaults, its run function, and, for the
operator's figure, a key and a colour. `plan` (in `planners`), ``cspace-assist plan --planner
list``, the command line's option checks, the figure's overlay keys and the bench's methods
all read `PLANNERS`, so a planner registered with `register` is everywhere at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from cspace_assist.core.errors import InputError
from cspace_assist.core.text import number_word

__all__ = ["FAMILIES", "PLANNERS", "Option", "Planner", "register", "unregister"]

#: The families of planners: the reference the others are measured against, planners that
#: sense as they go, and sampling planners (seeded).
FAMILIES: tuple[str, ...] = ("reference", "sensor-based", "sampling")


@dataclass(frozen=True)
class Option:
    """One option of a planner.

    Parameters
    ----------
    name : str
        As `planners.plan` takes it (``time_limit``); the command line spells it
        ``--time-limit``.
    kind : type
        ``int``, ``float``, ``bool`` or ``str``.
    default : object
        Used when the option is not given; None for an integer that depends on the arm
        (the map resolution).
    help : str
    choices : tuple, optional
        The values a ``str`` option takes.
    low, high : float
        The closed range of a number (``low`` open when ``low_open``).
    """

    name: str
    kind: type
    default: Any
    help: str
    choices: tuple[Any, ...] | None = None
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False

    def check(self, planner: str, value: Any) -> Any:
        """Return ``value`` of this option's kind, or raise `InputError` naming the option."""
        if value is None and self.default is None:
            return None
        where = f"{planner}: option {self.name}"
        if self.kind is bool:
            if not isinstance(value, bool):
                raise InputError(f"{where} must be true or false, got {value!r}")
            return value
        if self.kind is str:
            if value not in (self.choices or (value,)) or not isinstance(value, str):
                raise InputError(f"{where} must be one of {', '.join(self.choices)}, got "
                                 f"{value!r}")
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (
                self.kind is int and int(value) != value):
            raise InputError(f"{where} must be {'an integer' if self.kind is int else 'a number'}"
                             f", got {value!r}")
        low_ok = value > self.low if self.low_open else value >= self.low
        if not (low_ok and value <= self.high):
            bracket = "(" if self.low_open else "["
            raise InputError(f"{where} must be in {bracket}{self.low:g}, {self.high:g}], got "
                             f"{value!r}")
        return self.kind(value)


@dataclass(frozen=True)
class Planner:
    """The record of one planner.

    Parameters
    ----------
    name : str
    family : {"reference", "sensor-based", "sampling"}
    description : str
        One line.
    dofs : tuple of int
        The numbers of joints of the arms it plans for.
    options : dict of str to Option
    run : callable
        ``run(scene, **options) -> PlanResult``, every option given.
    key, colour : str, optional
        The operator's figure runs the planner from the arm's configuration on this key and
        draws its path in this colour.
    in_time : bool
        Whether it plans among moving obstacles (in space and time, its result with
        ``times``); the others plan static scenes only.
    """

    name: str
    family: str
    description: str
    dofs: tuple[int, ...]
    options: dict[str, Option]
    run: Callable[..., Any] = field(repr=False)
    key: str | None = None
    colour: str | None = None
    in_time: bool = False

    @property
    def seeded(self) -> bool:
        """Return whether a seed changes its result: a sampling planner that takes one.

        The built-in deterministic planners take a seed too (recorded, without effect), so
        that one set of options serves every planner.
        """
        return self.family == "sampling" and "seed" in self.options

    def takes(self, dof: int) -> bool:
        """Return whether the planner plans for an arm of ``dof`` joints."""
        return dof in self.dofs

    def arms(self) -> str:
        """Return the arms it takes in words: ``"two-link"``, ``"two- to four-link"``.

        The joint counts it takes are consecutive (2, 3, ...).
        """
        names = [number_word(d) for d in self.dofs]
        if len(names) == 1:
            return f"{names[0]}-link"
        joined = " and " if len(names) == 2 else " to "
        return f"{names[0]}-{joined}{names[-1]}-link"

    def check_options(self, given: dict[str, Any]) -> dict[str, Any]:
        """Return every option, the given ones checked, the others at their defaults.

        Raises
        ------
        InputError
            For an option the planner does not take (named, with those it takes) or a bad value.
        """
        unknown = [k for k in given if k not in self.options]
        if unknown:
            takes = ", ".join(self.options) or "no options"
            raise InputError(f"{self.name} takes no option {unknown[0]} (it takes: {takes})")
        return {name: option.check(self.name, given[name]) if name in given else option.default
                for name, option in self.options.items()}

    def pick(self, **candidates: Any) -> dict[str, Any]:
        """Return those of ``candidates`` that the planner takes (the bench's common settings)."""
        return {k: v for k, v in candidates.items() if k in self.options}


#: Every planner `planners.plan` runs, by name, in the order they were registered.
PLANNERS: dict[str, Planner] = {}


def register(planner: Planner) -> Planner:
    """Add a planner to `PLANNERS` (replacing one of the same name); return it.

    Examples
    --------
    >>> import dataclasses
    >>> from planners import PLANNERS
    >>> mine = register(dataclasses.replace(PLANNERS["rrtconnect"], name="my-rrtconnect", key=None))
    >>> "my-rrtconnect" in PLANNERS
    True
    >>> unregister("my-rrtconnect")
    """
    if planner.family not in FAMILIES:
        raise InputError(f"{planner.name}: family must be one of {', '.join(FAMILIES)}, got "
                         f"{planner.family!r}")
    PLANNERS[planner.name] = planner
    return planner


def unregister(name: str) -> None:
    """Remove a planner from `PLANNERS`.

    Examples
    --------
    >>> import dataclasses
    >>> from planners import PLANNERS
    >>> _ = register(dataclasses.replace(PLANNERS["prm"], name="my-prm", key=None))
    >>> unregister("my-prm")
    >>> "my-prm" in PLANNERS
    False
    """
    PLANNERS.pop(name, None)
