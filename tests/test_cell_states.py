"""The hardware cell's state table (cylplan.widgets.cell_states), move by move, as h11 tests its own."""

import pytest

from cylplan.widgets import cell_states as cs


def test_every_state_has_its_moves_and_every_move_ends_in_a_state():
    assert set(cs.TRANSITIONS) == set(cs.STATES)
    for state, targets in cs.TRANSITIONS.items():
        assert targets <= set(cs.STATES), state
        assert cs.move(state, state) == state  # staying, to say something new


@pytest.mark.parametrize("state", cs.STATES)
def test_e_stop_is_reachable_from_every_state_and_only_clearing_leaves_it(state):
    assert state == "e-stopped" or cs.move(state, "e-stopped") == "e-stopped"
    if state not in ("e-stopped", "e-stop cleared"):
        with pytest.raises(cs.StateError):
            cs.move("e-stopped", state)  # nothing leaves e-stopped but clearing it
    assert cs.TRANSITIONS["e-stopped"] == frozenset({"e-stop cleared"})


@pytest.mark.parametrize("moving", cs.MOVING)
def test_a_stream_ends_completed_stopped_e_stopped_or_failed_and_is_never_a_dry_run(moving):
    for end in ("completed", "stopped", "e-stopped", "failed"):
        assert cs.move(moving, end) == end
    with pytest.raises(cs.StateError, match=f"from '{moving}' to 'dry run'"):
        cs.move(moving, "dry run")


def test_a_stream_begins_only_by_approaching_from_rest():
    for rest in ("idle", "dry run", "refused", "stopped", "completed", "failed"):
        assert cs.move(rest, "approaching") == "approaching"
        with pytest.raises(cs.StateError):
            cs.move(rest, "streaming")  # the arm first moves slowly to the first set
    assert cs.move("e-stop cleared", "streaming") == "streaming"  # a resume after the last executed set


def test_an_unknown_state_is_named():
    with pytest.raises(cs.StateError, match="'flying' is not a state"):
        cs.move("idle", "flying")


def test_a_streams_status_moves_only_as_its_table_allows():
    from cylplan import HardwareError
    from cylplan.hardware.stream_sets import STREAM_TRANSITIONS, StreamRun

    run = StreamRun()
    assert run.status == "running" and set(STREAM_TRANSITIONS["running"]) == {"completed", "stopped", "estopped"}
    run.to("estopped")
    run.to("estopped")  # an EST seen twice
    run.to("running")   # resumed after the e-stop was cleared
    run.to("completed")
    with pytest.raises(HardwareError, match="from 'completed' to 'running'"):
        run.to("running")  # a finished stream is not resumed: a new one is started
