"""The optuna storage of a study, made to outlive a database that restarts or drops connections.

Workers on many machines share one PostgreSQL (or MySQL) database. When it restarts, every
pooled connection dies and any query in flight fails; optuna would fail the trial that made
it (and a heartbeat that fails lets other workers fail a trial that is still running). Here
every storage call optuna makes is retried, with a growing pause, for as long as the error is
a lost or refused connection, up to :data:`RETRY_S` seconds; connections are checked before
use (``pool_pre_ping``) so the dead ones are replaced instead of failing the first query.
Other errors are raised at once. A retried write that had in fact been committed before its
connection broke is recognised where optuna would otherwise refuse it (finishing a trial
twice).
"""

from __future__ import annotations

import functools
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from optuna.exceptions import (
    ExperimentalWarning,
    StorageInternalError,
    UpdateFinishedTrialError,
)
from optuna.storages import RDBStorage
from optuna.trial import TrialState
from sqlalchemy import exc as sqlalchemy_exc

T = TypeVar("T")

#: Seconds a storage call keeps retrying while the database cannot be reached.
RETRY_S = 600.0
#: Seconds between two heartbeats of a running trial (at most; a short grace beats faster).
HEARTBEAT_S = 30
#: Seconds to wait for a TCP connection to the database before retrying.
CONNECT_TIMEOUT_S = 10

_DISCONNECT_WORDS = (
    "connection refused",
    "terminating connection",
    "server closed the connection",
    "connection is closed",
    "the database system is starting up",
    "the database system is shutting down",
    "could not connect",
    "connection timeout",
    "connection reset",
    "ssl syscall error",
    "lost connection",
)


def is_disconnect(error: BaseException) -> bool:
    """Whether ``error`` (or an error it was raised from) says the database connection was
    lost or refused, so that trying again later can succeed."""
    seen: BaseException | None = error
    while seen is not None:
        if isinstance(seen, sqlalchemy_exc.DBAPIError) and seen.connection_invalidated:
            return True
        if isinstance(seen, (sqlalchemy_exc.OperationalError, sqlalchemy_exc.InterfaceError)):
            text = str(seen).lower()
            if any(word in text for word in _DISCONNECT_WORDS):
                return True
        seen = seen.__cause__ or seen.__context__
    return False


_local = threading.local()


def with_retries(
    call: Callable[[], T],
    retry_s: float = RETRY_S,
    on_wait: Callable[[BaseException], None] | None = None,
) -> T:
    """``call()``, called again while it fails with a lost connection (:func:`is_disconnect`),
    pausing 0.5 s, 1 s, 2 s ... up to 10 s between tries, for at most ``retry_s`` seconds;
    ``on_wait`` is given the first such error before the first pause. Only the outermost of
    nested retried calls retries. Returns what ``call`` returns."""
    if getattr(_local, "retrying", False):
        return call()
    _local.retrying = True
    try:
        deadline, pause, told = time.monotonic() + retry_s, 0.5, False
        while True:
            try:
                return call()
            except Exception as error:
                if not is_disconnect(error) or time.monotonic() + pause > deadline:
                    raise
                if on_wait is not None and not told:
                    on_wait(error)
                    told = True
            time.sleep(pause)
            pause = min(pause * 2, 10.0)
    finally:
        _local.retrying = False


#: The RDBStorage methods that reach the database (those optuna's cache and heartbeat call).
RETRIED = (
    "create_new_study", "delete_study", "set_study_user_attr", "set_study_system_attr",
    "get_study_id_from_name", "get_study_name_from_id", "get_study_directions",
    "get_study_user_attrs", "get_study_system_attrs", "get_trial_user_attrs",
    "get_trial_system_attrs", "get_all_studies", "create_new_trial", "_create_new_trial",
    "set_trial_param", "_set_trial_param", "get_trial_param", "set_trial_intermediate_value",
    "set_trial_user_attr", "set_trial_system_attr", "get_trial_id_from_study_id_trial_number",
    "get_trial", "get_all_trials", "_get_trials", "get_best_trial", "_get_best_trial_id",
    "record_heartbeat", "_get_stale_trial_ids",
)  # fmt: skip


def _retried(method: Callable[..., T]) -> Callable[..., T]:
    @functools.wraps(method)
    def call(self: Any, *args: Any, **kwargs: Any) -> T:
        return with_retries(lambda: method(self, *args, **kwargs), self.retry_s)

    return call


class ResilientRDBStorage(RDBStorage):
    """optuna's RDBStorage whose database calls (:data:`RETRIED`) are retried while the
    connection is lost, for ``retry_s`` seconds."""

    retry_s: float = RETRY_S

    def set_trial_state_values(
        self, trial_id: int, state: TrialState, values: Sequence[float] | None = None
    ) -> bool:
        """optuna's, retried; a retry that finds the trial already in ``state`` (the first
        try's commit went through, its answer was lost) succeeds."""
        tries = 0

        def once() -> bool:
            nonlocal tries
            tries += 1
            try:
                return RDBStorage.set_trial_state_values(self, trial_id, state, values)
            except UpdateFinishedTrialError:
                if tries > 1 and RDBStorage.get_trial(self, trial_id).state == state:
                    return True
                raise

        return with_retries(once, self.retry_s)


for _name in RETRIED:
    setattr(ResilientRDBStorage, _name, _retried(getattr(RDBStorage, _name)))


def check_storage_url(url: str) -> None:
    """``ValueError`` (one line naming ``--storage``, the password masked) unless ``url`` is
    a database URL whose dialect SQLAlchemy can load here."""
    from sqlalchemy.engine import make_url

    from navbench.redaction import mask_uri

    try:
        make_url(url).get_dialect()
    except (sqlalchemy_exc.ArgumentError, sqlalchemy_exc.NoSuchModuleError):
        raise ValueError(
            f"--storage: {mask_uri(url)} is not a database URL optuna takes "
            "(sqlite:///file.db, postgresql://user@host/db, mysql://...); fix it, or leave it "
            "out for the local store"
        ) from None


def first_line(error: BaseException) -> str:
    """The first line of the database driver's own message in ``error`` (SQLAlchemy wraps it
    as ``orig``), for a one-line error."""
    seen: BaseException = error
    while not isinstance(seen, sqlalchemy_exc.DBAPIError) and (seen.__cause__ or seen.__context__):
        seen = seen.__cause__ or seen.__context__  # type: ignore[assignment]
    text = str(getattr(seen, "orig", None) or seen).strip()
    return text.splitlines()[0] if text else type(seen).__name__


def check_storage(
    url: str,
    on_wait: Callable[[BaseException], None] | None = None,
    retry_s: float | None = None,
    folder_made: bool = False,
) -> None:
    """``ValueError`` (one line naming ``--storage``, the password masked) unless ``url`` is
    a database URL optuna takes (:func:`check_storage_url`) that can be used: a SQLite
    file's folder exists (unless ``folder_made``: the sweep makes it, as the default's under
    ``--runs``) and a file already there opens (optuna stamps its tables into a file that has
    none; no file is created); a server's database is
    connected to, retried while it refuses for ``retry_s`` seconds (:data:`RETRY_S` by
    default) with ``on_wait`` told why before the first pause, and its tables made as
    :func:`open_storage` makes them. Both must hold optuna's current table schema."""
    from sqlalchemy.engine import make_url

    from navbench.redaction import mask_uri

    check_storage_url(url)
    parsed, shown = make_url(url), mask_uri(url)
    if parsed.get_backend_name() == "sqlite":
        database = parsed.database or ":memory:"
        if database == ":memory:" or database.startswith("file:"):
            return
        if not Path(database).parent.is_dir() and not folder_made:
            raise ValueError(
                f"--storage: {shown}: folder {Path(database).parent} does not exist; create "
                "it, or give a file in a folder that does"
            )
        if not Path(database).is_file():
            return  # a new store: the sweep makes it
    wait_s, start = RETRY_S if retry_s is None else retry_s, time.monotonic()
    try:
        storage = open_storage(url, retry_s=wait_s, on_wait=on_wait)
    except ImportError as error:  # the dialect's driver (mysqlclient, psycopg2, ...)
        raise ValueError(
            f"--storage: {shown}: its database driver is not installed ({first_line(error)}); "
            "install it with pip, or name one that is (postgresql+psycopg://...)"
        ) from None
    except RuntimeError as error:  # optuna's tables of another version: the fix is in it
        raise ValueError(f"--storage: {shown}: {first_line(error)}") from None
    except (sqlalchemy_exc.SQLAlchemyError, StorageInternalError) as error:
        why = first_line(error)
        if is_disconnect(error):
            raise ValueError(
                f"--storage: {shown} did not answer for {time.monotonic() - start:.0f} s "
                f"({why}); start the database, or fix the host and port"
            ) from None
        raise ValueError(f"--storage: {shown}: {why}; fix the URL or the database") from None
    storage.engine.dispose()


def open_storage(
    url: str,
    dead_worker_s: int = 120,
    retry_s: float = RETRY_S,
    on_wait: Callable[[BaseException], None] | None = None,
) -> Any:
    """The study storage at ``url`` (any optuna RDB URL), with connection checks and retries
    as the module docstring says, and heartbeats: a running trial whose worker has not beaten
    for ``dead_worker_s`` seconds is failed by the next worker that looks. The first
    connection is retried too (a database that is restarting when a worker starts; ``on_wait``
    is told why before the first pause)."""
    check_storage_url(url)
    engine_kwargs: dict[str, Any] = {}
    if not url.startswith("sqlite"):
        engine_kwargs["pool_pre_ping"] = True
        if url.startswith("postgresql"):
            engine_kwargs["connect_args"] = {"connect_timeout": CONNECT_TIMEOUT_S}

    def connect() -> Any:
        with warnings.catch_warnings():  # heartbeats are "experimental" in optuna's words
            warnings.simplefilter("ignore", ExperimentalWarning)
            return ResilientRDBStorage(
                url,
                engine_kwargs=engine_kwargs,
                heartbeat_interval=min(HEARTBEAT_S, max(1, dead_worker_s // 4)),
                grace_period=dead_worker_s,
            )

    storage = with_retries(connect, retry_s, on_wait)
    storage.retry_s = retry_s
    return storage
