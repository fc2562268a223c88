"""The study storage's retries (navbench.tuning.storage); the real database restart is in
tests/many_machines/test_storage_faults.py."""

import optuna
import pytest
from optuna.trial import TrialState
from sqlalchemy import exc as sqlalchemy_exc

from navbench.tuning import storage as resilient


def _lost(text="terminating connection due to administrator command"):
    return sqlalchemy_exc.OperationalError("SELECT 1", {}, Exception(text))


def test_lost_connections_are_told_from_other_errors():
    assert resilient.is_disconnect(_lost())
    assert resilient.is_disconnect(_lost("connection refused"))
    wrapped = optuna.exceptions.StorageInternalError("during the commit")
    wrapped.__cause__ = _lost()  # how optuna raises it
    assert resilient.is_disconnect(wrapped)
    assert not resilient.is_disconnect(_lost("value too long for type character varying(512)"))
    assert not resilient.is_disconnect(ValueError("connection refused"))


def test_a_call_is_retried_while_its_connection_is_lost(monkeypatch):
    monkeypatch.setattr(resilient.time, "sleep", lambda s: None)
    calls = []

    def flaky():
        calls.append(1)
        if len(calls) < 4:
            raise _lost()
        return "answer"

    assert resilient.with_retries(flaky) == "answer" and len(calls) == 4


def test_other_errors_are_not_retried_and_retries_end(monkeypatch):
    monkeypatch.setattr(resilient.time, "sleep", lambda s: None)
    calls = []

    def broken():
        calls.append(1)
        raise _lost("integer out of range")

    with pytest.raises(sqlalchemy_exc.OperationalError):
        resilient.with_retries(broken)
    assert len(calls) == 1
    clock = iter(range(0, 10_000, 7))
    monkeypatch.setattr(resilient.time, "monotonic", lambda: next(clock))

    def down():
        calls.append(1)
        raise _lost()

    with pytest.raises(sqlalchemy_exc.OperationalError):
        resilient.with_retries(down, retry_s=60)
    assert 2 < len(calls) < 12  # gave up after about a minute of pauses


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")
@pytest.mark.filterwarnings("ignore::optuna.exceptions.ExperimentalWarning")
def test_a_trial_finished_by_a_try_whose_answer_was_lost_is_finished(tmp_path, monkeypatch):
    """The first try commits and then loses its connection; the retry finds the trial already
    complete and succeeds instead of failing the trial as finished twice."""
    monkeypatch.setattr(resilient.time, "sleep", lambda s: None)
    storage = resilient.open_storage(f"sqlite:///{tmp_path / 'optuna.db'}")
    study = optuna.create_study(storage=storage, study_name="s")
    trial = study.ask()
    real = optuna.storages.RDBStorage.set_trial_state_values
    tries = []

    def commit_then_lose(self, trial_id, state, values=None):
        tries.append(state)
        done = real(self, trial_id, state, values)
        if len(tries) == 1:
            raise _lost()
        return done

    monkeypatch.setattr(optuna.storages.RDBStorage, "set_trial_state_values", commit_then_lose)
    study.tell(trial, 0.5)
    assert len(tries) == 2
    assert study.trials[0].state == TrialState.COMPLETE and study.trials[0].value == 0.5
