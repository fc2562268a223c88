"""Phase timing: nothing is recorded outside a profile, everything inside one."""

import time

from navbench.profiling import phase, recording


def test_phases_are_timed_only_while_recording():
    with phase("env"):
        pass
    with recording() as totals:
        for _ in range(2):
            with phase("env"):
                time.sleep(0.01)
        with phase("acting"):
            pass
    assert set(totals) == {"env", "acting"}
    assert totals["env"] >= 0.02 and totals["acting"] < totals["env"]
    with phase("env"):
        time.sleep(0.01)
    assert totals["env"] < 0.03  # the block after the profile was not added
