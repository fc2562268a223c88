"""Where evaluations go in MLflow: each one's artifact folder is its own, in time order."""

from navbench.evaluation.recording import evaluation_folder


def test_two_evaluations_in_one_second_get_folders_of_their_own_in_time_order():
    now = 1_797_280_000.25
    first, second, later = (
        evaluation_folder(now),
        evaluation_folder(now),
        evaluation_folder(now + 0.5),
    )
    assert first != second and first.startswith("evaluation/20261214T")
    assert first[:-7] == second[:-7]  # same millisecond: only the random tag differs
    assert max(first, second) < later  # names sort as the evaluations were made
