"""The hardware-connect cell's states and the moves between them, as a table: no widgets, no I/O.

As h11 keeps its protocol's state machine in one table of transitions
(python-hyper/h11, ``_state.py``), the cell's lives here: ``TRANSITIONS``
says, for each state, the states it may move to, and ``HardwareCell`` checks
every move it makes against it (``move``), so a move the table does not allow
is a bug that raises, not a readout that lies. The cell's buttons and its
stream thread decide *when* to move; this module decides *whether* they may.

The rules a reader can check at a glance: nothing leaves ``e-stopped`` but
clearing it; a stream (approaching, streaming, paused) ends completed,
stopped, e-stopped or failed, and is never "dry run" in between; E-stop is
reachable from every state.
"""

from __future__ import annotations

#: Every state of the cell; ``HardwareCell.state`` is one of these.
STATES = ("idle", "dry run", "refused", "approaching", "streaming", "paused", "stopped", "e-stopped",
          "e-stop cleared", "completed", "failed")
#: The states of a stream in progress: one stream at a time.
MOVING = ("approaching", "streaming", "paused")
_AT_REST = ("idle", "dry run", "refused", "stopped", "completed", "failed")
_ENDS = ("completed", "stopped", "e-stopped", "failed")

#: state -> the states it may move to (staying in a state, to say something new, is always allowed).
TRANSITIONS: dict[str, frozenset[str]] = {
    **{rest: frozenset({"dry run", "refused", "failed", "approaching", "e-stopped"}) for rest in _AT_REST},
    "approaching": frozenset({"streaming", "paused", *_ENDS}),
    "streaming": frozenset({"paused", *_ENDS}),
    "paused": frozenset({"approaching", "streaming", *_ENDS}),
    "e-stopped": frozenset({"e-stop cleared"}),
    "e-stop cleared": frozenset({"approaching", "streaming", "dry run", "refused", "failed", "e-stopped"}),
}


class StateError(RuntimeError):
    """A move the table does not allow: a bug in the cell, named with both states."""


def move(current: str, new: str) -> str:
    """``new``, if the table lets ``current`` move there (or it is ``current``); else a ``StateError``."""
    if new not in TRANSITIONS:
        raise StateError(f"{new!r} is not a state of the cell (one of {', '.join(STATES)})")
    if new != current and new not in TRANSITIONS[current]:
        raise StateError(f"the cell cannot move from {current!r} to {new!r}: allowed {sorted(TRANSITIONS[current])}")
    return new
