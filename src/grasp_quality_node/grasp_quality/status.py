"""The status words of the suite, as string enums (each compares equal to its word).

`Status` is an engine evaluation's, `PatchType` a contact patch's, `FingerStatus` how a finger's
closing ended, `RecordStatus` a search record's and `SearchStrategy` how a search chooses its
points. Messages carry the words (`str(member)`).
"""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """Outcome of `Engine.evaluate`."""

    OK = "ok"  # scored (force closure or not)
    COLLISION = "collision"  # the open hand penetrates the object: not scored


class PatchType(StrEnum):
    """Kind of a contact patch (Miller & Allen 1999, section 3.3.1)."""

    POINT = "point"  # one vertex
    LINE = "line"  # two end points
    PLANE = "plane"  # the corners of a convex polygon


class FingerStatus(StrEnum):
    """How closing one finger ended."""

    CONTACT = "contact"  # a link it moves touches the object
    LIMIT = "limit"  # the closing joint reached its far limit touching nothing
    BLOCKED = "blocked"  # touching already at its open value
    STALLED = "stalled"  # the search's safety net of samples ran out


class RecordStatus(StrEnum):
    """Outcome of one grid point of a search."""

    EVALUATED = "evaluated"  # a server scored it
    COLLISION = "collision"  # the open hand penetrates the object (pre-check or server)
    ERROR = "error"  # refused, or no server answered


class ContactModel(StrEnum):
    """How a point contact transmits wrenches (EvaluateGrasp.contact_model)."""

    HARD = "hard"  # point contact with Coulomb friction (the paper's)
    SOFT = "soft"  # plus torsion about the normal (linearised soft finger)


class SearchStrategy(StrEnum):
    """How a grasp search chooses the configurations it evaluates."""

    GRID = "grid"  # every point of a pose grid (the paper's search)
    OPTIMIZE = "optimize"  # an optimiser's proposals within bounds, up to a budget


__all__ = ["Status", "PatchType", "FingerStatus", "RecordStatus", "ContactModel", "SearchStrategy"]
