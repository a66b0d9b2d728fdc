"""The operator console, headless: a trial's lock and clock, what is shown, the messages."""

import numpy as np
import pytest

from cspace_assist import load_scene
from cspace_assist.operators.console import MESSAGE_HOLD_S, Console, TrialLock
from cspace_assist.operators.session import OperatorSession


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def console(modes=("joint", "tip"), panes=("wspace",), limit=30.0, scene="paper-fig3"):
    clock = Clock()
    session = OperatorSession(load_scene(scene), clock=clock)
    return Console(session, trial=TrialLock(modes, "Trial 1 of 2", limit, panes),
                   clock=clock), clock


def test_a_trial_allows_its_modes_only_and_starts_in_the_first():
    c, _ = console()
    assert c.session.mode == "joint"
    assert c.allows("tip") and c.allows("joint") and c.message == ""
    assert not c.allows("cspace")
    assert c.message == "this trial allows joint and tip modes only"
    single, _ = console(modes=("cspace",), panes=("wspace", "cspace"))
    assert not single.allows("joint") and single.message == "this trial allows cspace mode only"


def test_a_trial_shows_its_panes_only_and_no_trial_shows_both():
    c, _ = console()
    assert c.shows("wspace") and not c.shows("cspace")
    free = Console(OperatorSession(load_scene("open")))
    assert free.shows("wspace") and free.shows("cspace") and free.allows("cspace")


def test_a_message_stays_its_hold_and_another_replaces_it_at_once():
    c, clock = console()
    c.say("refused: the arm would touch O2")
    clock.now += MESSAGE_HOLD_S - 0.1
    c.say("")  # an accepted move
    assert c.message == "refused: the arm would touch O2"
    c.say("out of reach")
    assert c.message == "out of reach"
    clock.now += MESSAGE_HOLD_S
    c.say("")
    assert c.message == ""


def test_the_clock_ends_the_trial_on_time_with_the_countdown_beside_the_message():
    c, clock = console(limit=30.0)
    c.say("this trial allows joint and tip modes only")
    clock.now += 29.2
    assert not c.tick() and not c.over
    fields = c.status_fields()
    assert "1 s left" in fields and fields[-1] == "this trial allows joint and tip modes only"
    clock.now += 1.0
    assert c.tick() and c.over and c.message == "time is up"
    assert not c.tick()  # once


def test_the_clock_ends_the_trial_when_the_target_is_reached():
    c, clock = console(modes=("cspace",), panes=("wspace", "cspace"), scene="open")
    target = np.array(c.session.scene.target.config)
    for _ in range(400):
        clock.now += 0.05
        c.session.request_config(c.session.config + (target - c.session.config))
        if c.session.reached:
            break
    assert c.session.reached
    assert c.tick() and c.message == "target reached: trial done"
    assert "REACHED" in c.status_fields()


@pytest.mark.parametrize("known", [None, 0.25])
def test_the_status_fields_are_the_sessions_figures(known):
    c, _ = console()
    fields = c.status_fields(known)
    assert fields[0] == "mode joint" and fields[2] == "length   0.000 rad"
    assert ("known 25.0%" in fields) is (known is not None)
