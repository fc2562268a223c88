"""A Ctrl-C held until work that must not stop half done has finished; a second one at once."""

import os
import signal

import pytest

from navbench.interrupts import held_interrupt


def test_a_first_ctrl_c_is_held_until_the_block_ends_and_said_once():
    said, done = [], []
    with held_interrupt(said.append, "logging") as held:
        os.kill(os.getpid(), signal.SIGINT)
        done.append("rest of the work")
    assert done == ["rest of the work"] and held.interrupted
    assert said == ["Ctrl-C: finishing logging first (Ctrl-C again to stop at once, half done)"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_a_second_ctrl_c_stops_at_once_and_none_holds_nothing():
    with pytest.raises(KeyboardInterrupt), held_interrupt(lambda line: None, "logging"):
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGINT)
        pytest.fail("went on after the second Ctrl-C")
    with held_interrupt(lambda line: None, "logging") as held:
        pass
    assert not held.interrupted
