"""hesa's Ctrl-C and SIGTERM: raised at once, or held until a ROS spin has returned."""

import os
import signal
import time

from hesa_bringup import interrupts
import pytest


@pytest.fixture
def installed():
    previous = interrupts.install()
    try:
        yield
    finally:
        interrupts.restore(previous)


def _wait_for_signal():
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:   # the handler runs between two bytecodes
        time.sleep(0.01)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_deferred_block_is_raised_when_it_ends(installed, sig):
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.deferred():
            os.kill(os.getpid(), sig)
            time.sleep(0.1)          # the handler ran in here and only noted it
            reached.append('end of block')
    assert reached == ['end of block'] and interrupts.received == [sig]
    with interrupts.deferred():      # nothing left pending: the next block ends quietly
        pass


def test_a_signal_outside_is_raised_at_once_and_sigterm_is_told_apart(installed):
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGTERM)
        _wait_for_signal()
    assert interrupts.received == [signal.SIGTERM]


def test_restore_puts_the_previous_handlers_back():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    interrupts.restore(interrupts.install())
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_calling_runs_an_action_instead_of_raising_and_restores(installed):
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    called = []
    with interrupts.calling(lambda: called.append(True)):
        os.kill(os.getpid(), signal.SIGTERM)
        os.kill(os.getpid(), signal.SIGINT)
        _wait_until(lambda: len(called) == 2)
    assert called == [True, True]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def _wait_until(predicate):
    deadline = time.monotonic() + 5.0
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
