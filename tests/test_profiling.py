"""Phase timing: nothing outside a profile; inside one, exclusive times per phase."""

from navbench.profiling import phase, recording


class Clock:
    """A clock that moves only when told to (seconds)."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_phases_are_timed_only_while_recording_and_exclusively():
    clock = Clock()
    with phase("env"):
        clock.now += 5.0  # no profile on: not recorded anywhere
    with recording(clock) as totals:
        with phase("logging"):
            clock.now += 1.0
            with phase("validation"):  # nested: its time is not the outer phase's
                clock.now += 2.0
            clock.now += 0.5
        for _ in range(2):
            with phase("env"):
                clock.now += 0.25
    assert totals == {"logging": 1.5, "validation": 2.0, "env": 0.5}
    with phase("env"):
        clock.now += 1.0
    assert totals["env"] == 0.5  # the block after the profile was not added
