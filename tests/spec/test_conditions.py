import pytest

from navbench.spec.conditions import check_condition_values

NAMES = {"fault": "--fault", "fault_probs": "--fault-probs", "sensor_noise": "--sensor-noise"}


@pytest.mark.parametrize(
    ("fault", "probs", "noises", "message"),
    [
        ("stuck", [0.0], [0.0], "--fault: must be none, delay or runaway, got 'stuck'"),
        ("delay", [0.1, 1.5], [0.0], "--fault-probs: probabilities must be in [0, 1], got 0.1,1.5"),
        ("none", [0.0, 0.2], [0.0], "--fault-probs: set --fault to delay or runaway with it"),
        ("none", [0.0], [0.05, -0.1], "--sensor-noise: must be >= 0, got 0.05,-0.1"),
    ],
)
def test_a_value_no_condition_can_take_is_named_as_its_input_is(fault, probs, noises, message):
    with pytest.raises(ValueError, match="^" + message.replace("[", r"\[").replace("]", r"\]")):
        check_condition_values(fault, probs, noises, NAMES)


def test_faults_at_probability_zero_and_noise_zero_are_conditions():
    check_condition_values("none", [0.0], [0.0], NAMES)
    check_condition_values("runaway", [0.0, 1.0], [0.0, 0.1], NAMES)
