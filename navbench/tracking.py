"""MLflow, the navbench way: a local sqlite store by default, batched metrics, quiet logs.

The default store is ``sqlite:///<abs out>/mlflow.db`` with artifacts under ``<out>/mlartifacts``
(no server to start); ``MLFLOW_TRACKING_URI`` or an explicit URI (``http://host:5000``, any
database URL) points elsewhere. An HTTP server is probed before anything is created, so an
unreachable one fails fast with one line.
"""

from __future__ import annotations

import contextlib
import logging
import os
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any, TypeVar

from navbench.atomic import check_writable_folder
from navbench.redaction import mask_uri

T = TypeVar("T")

PARENT_TAG = "mlflow.parentRunId"
KIND_TAG = "navbench.kind"
#: What a training run is called in report rows, e.g. ``dl-td3`` (see ``variant_label``).
VARIANT_TAG = "navbench.variant"
#: A training run's report group (``tracking.group``): the runs of a group are one report row.
GROUP_TAG = "navbench.group"
#: Set on a training run once a checkpoint of it reached the store: from then on a resume
#: that finds no checkpoint is refused, never trained again from the start.
CHECKPOINTED_TAG = "navbench.checkpointed"
MAX_BATCH = 1000  # MLflow's limit of metrics per log_batch call


class TrackingError(RuntimeError):
    """A tracking problem phrased as one line for the user."""


def quiet_mlflow() -> None:
    """Keep MLflow's, alembic's and SQLAlchemy's logging off the terminal (errors only), and
    MLflow's "View run at" lines that a tracking server's runs print when they end."""
    os.environ.setdefault("MLFLOW_LOGGING_LEVEL", "ERROR")
    os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
    os.environ.setdefault("MLFLOW_SUPPRESS_PRINTING_URL_TO_STDOUT", "true")  # "View run at"
    for name in ("mlflow", "alembic", "sqlalchemy", "urllib3"):
        logging.getLogger(name).setLevel(logging.ERROR)


def default_tracking_uri(out: Path) -> str:
    """``MLFLOW_TRACKING_URI`` if set, else the sqlite file under ``out``."""
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    return f"sqlite:///{(out / 'mlflow.db').resolve()}"


def sqlite_path(uri: str) -> Path | None:
    """The database file of a ``sqlite:///`` URI, else None."""
    prefix = "sqlite:///"
    return Path(uri[len(prefix) :]) if uri.startswith(prefix) else None


#: The tracking URI schemes MLflow takes ("" is a local folder; a database scheme may name
#: its driver, ``postgresql+psycopg://``).
TRACKING_SCHEMES = (
    "", "file", "http", "https", "sqlite", "postgresql", "mysql", "mssql", "databricks",
    "databricks-uc", "uc",
)  # fmt: skip


def _plugin_schemes() -> set[str]:
    """The schemes installed MLflow plugins add (the ``mlflow.tracking_store`` entry points)."""
    from importlib.metadata import entry_points

    return {point.name.lower() for point in entry_points(group="mlflow.tracking_store")}


def scheme_problem(uri: str) -> str | None:
    """What is wrong with ``uri``'s scheme (one line, without the field's name), or None for
    a scheme MLflow takes."""
    scheme = uri.split("://", 1)[0].split("+", 1)[0].lower() if "://" in uri else ""
    if scheme in TRACKING_SCHEMES or scheme in _plugin_schemes():
        return None
    return (
        f"{mask_uri(uri)} is not a tracking URI MLflow takes (http(s)://host:port, "
        "sqlite:///file.db, postgresql://..., a folder); fix it, or leave it unset for the "
        "local store"
    )


def check_reachable(uri: str, timeout_s: float = 3.0) -> None:
    """Raise :class:`TrackingError` if ``uri`` is not a tracking URI MLflow takes, or names
    an HTTP(S) tracking server that does not answer."""
    problem = scheme_problem(uri)
    if problem is not None:
        raise TrackingError(f"tracking.tracking_uri: {problem}")
    if not uri.startswith(("http://", "https://")):
        return
    try:
        with urllib.request.urlopen(uri.rstrip("/") + "/health", timeout=timeout_s):
            return
    except urllib.error.HTTPError:
        return  # it answered
    except (urllib.error.URLError, OSError, ValueError) as error:
        reason = getattr(error, "reason", error)
        raise TrackingError(
            f"tracking.tracking_uri: cannot reach the MLflow server at {mask_uri(uri)} ({reason}); "
            "start it, fix the URI, or leave it unset for the local store"
        ) from None


def git_commit() -> str:
    """The git commit of the navbench source tree, or ``"unknown"``."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


SQLITE_BUSY_RETRIES = 12  # about 1.5 minutes of retries on top of sqlite's own waits


def when_unlocked(call: Callable[[], T]) -> T:
    """``call()``, retried while a local sqlite store reports "database is locked" (other
    processes writing to it longer than sqlite's own wait). A failed write was rolled back, so
    retrying it is safe. Returns what ``call`` returns."""
    for attempt in range(SQLITE_BUSY_RETRIES):
        try:
            return call()
        except Exception as error:
            if "database is locked" not in str(error):
                raise
            time.sleep(min(1.0 + attempt, 10.0))
    return call()


@contextlib.contextmanager
def _exclusive_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``path`` (created if missing) for the block."""
    import fcntl

    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class Tracker:
    """An ``MlflowClient`` bound to one store, with navbench's conventions.

    Args:
        uri: the tracking URI.
        artifact_root: where new experiments keep artifacts (local stores only).
    """

    def __init__(self, uri: str, artifact_root: Path | None = None) -> None:
        quiet_mlflow()
        from mlflow.tracking import MlflowClient

        self.uri = uri
        self.artifact_root = artifact_root
        self.client = MlflowClient(tracking_uri=uri)

    @classmethod
    def connect(cls, tracking_uri: str | None, out: Path, create: bool = True) -> Tracker:
        """The tracker for ``tracking_uri`` (default: see :func:`default_tracking_uri`).

        Probes HTTP servers first. With ``create=False`` a local sqlite store that does not
        exist yet raises :class:`TrackingError` instead of being created.
        """
        uri = tracking_uri or default_tracking_uri(out)
        check_reachable(uri)
        db = sqlite_path(uri)
        if db is not None:
            given = tracking_uri or os.environ.get("MLFLOW_TRACKING_URI")
            if not create and not db.exists():
                where = "" if given else "; give --runs FOLDER for another local store"
                raise TrackingError(
                    f"tracking: no MLflow store at {db} (nothing was recorded there{where})"
                )
            check_writable_folder(db.parent, "tracking.tracking_uri" if given else "--runs")
            db.parent.mkdir(parents=True, exist_ok=True)
        root = (out / "mlartifacts").resolve() if db is not None else None
        if db is None:
            return cls(uri, root)

        # MLflow creates and migrates a new sqlite store on first use; two processes doing it
        # at once (two `navbench train` started together) corrupt the migration, so the first
        # use happens under an exclusive lock on a file beside the database. A store busy with
        # other writers ("database is locked" after sqlite's 5 s wait) is retried for a while.
        def first_use() -> Tracker:
            with _exclusive_lock(db.with_name(db.name + ".lock")):
                tracker = cls(uri, root)
                tracker.client.search_experiments(max_results=1)
            return tracker

        return when_unlocked(first_use)

    # ------------------------------------------------------------------------------- runs
    def experiment_id(self, name: str) -> str:
        """The id of experiment ``name``, created if missing."""
        found = self.client.get_experiment_by_name(name)
        if found is not None:
            return found.experiment_id
        location = None
        if self.artifact_root is not None:
            location = (self.artifact_root / name).as_uri()
        try:
            return self.client.create_experiment(name, artifact_location=location)
        except Exception:
            found = self.client.get_experiment_by_name(name)  # another process created it
            if found is None:
                raise
            return found.experiment_id

    def start_run(
        self,
        experiment_id: str,
        name: str | None,
        tags: Mapping[str, str],
        params: Mapping[str, str],
        parent: str | None = None,
    ) -> str:
        """Create a run (a child of ``parent`` if given) with tags and params; returns its id."""
        from mlflow.entities import Param

        all_tags = dict(tags)
        if parent is not None:
            all_tags[PARENT_TAG] = parent
        run = when_unlocked(
            lambda: self.client.create_run(experiment_id, tags=all_tags, run_name=name)
        )
        run_id = run.info.run_id
        items = [Param(k[:250], str(v)[:6000]) for k, v in params.items()]
        for i in range(0, len(items), 100):
            when_unlocked(partial(self.client.log_batch, run_id, params=items[i : i + 100]))
        return run_id

    def get_run(self, run_id: str) -> Any:
        """The MLflow run ``run_id``; :class:`TrackingError` if there is none."""
        from mlflow.exceptions import MlflowException

        try:
            return when_unlocked(lambda: self.client.get_run(run_id))
        except MlflowException:
            raise TrackingError(f"no run {run_id!r} in {mask_uri(self.uri)}") from None

    def children(self, parent_id: str, experiment_id: str) -> list[Any]:
        """The child runs of ``parent_id``."""
        query = f"tags.`{PARENT_TAG}` = '{parent_id}'"
        return self.search_runs([experiment_id], query, max_results=1000)

    # Every read and write below goes through when_unlocked: a store that other processes keep
    # busy is waited for, never failed on (the sweep, the report and evaluation use these).
    def search_runs(
        self,
        experiment_ids: list[str],
        filter_string: str = "",
        order_by: list[str] | None = None,
        max_results: int = 5000,
    ) -> list[Any]:
        """MLflow's ``search_runs`` (runs matching the filter, in ``order_by`` order)."""
        return when_unlocked(
            lambda: self.client.search_runs(
                experiment_ids, filter_string, order_by=order_by, max_results=max_results
            )
        )

    def experiment_by_name(self, name: str) -> Any:
        """The experiment called ``name`` (None if there is none)."""
        return when_unlocked(lambda: self.client.get_experiment_by_name(name))

    def experiment_name(self, experiment_id: str) -> str:
        """The name of the experiment with id ``experiment_id``."""
        return str(when_unlocked(lambda: self.client.get_experiment(experiment_id)).name)

    def experiments(self) -> list[Any]:
        """Every experiment in the store."""
        return when_unlocked(lambda: self.client.search_experiments())

    def set_tag(self, run_id: str, key: str, value: str) -> None:
        """Set tag ``key`` of the run."""
        when_unlocked(lambda: self.client.set_tag(run_id, key, value))

    def metric_history(self, run_id: str, key: str) -> list[Any]:
        """Every logged value of metric ``key`` (MLflow ``Metric`` objects)."""
        return when_unlocked(lambda: self.client.get_metric_history(run_id, key))

    def delete_run(self, run_id: str) -> None:
        """Delete a run (MLflow's soft delete: searches and the UI leave it out)."""
        when_unlocked(lambda: self.client.delete_run(run_id))

    def set_status(self, run_id: str, status: str) -> None:
        """Mark a run FINISHED, KILLED, FAILED or RUNNING."""
        if status == "RUNNING":
            when_unlocked(lambda: self.client.update_run(run_id, status="RUNNING"))
        else:
            when_unlocked(lambda: self.client.set_terminated(run_id, status=status))

    def log_artifact(self, run_id: str, path: Path, artifact_path: str | None = None) -> None:
        """Copy a local file into the run's artifacts."""
        when_unlocked(lambda: self.client.log_artifact(run_id, str(path), artifact_path))

    def log_text(self, run_id: str, text: str, artifact_file: str) -> None:
        """Store ``text`` as an artifact file of the run."""
        when_unlocked(lambda: self.client.log_text(run_id, text, artifact_file))

    def download(self, run_id: str, path: str, dst: Path) -> Path:
        """Download artifact ``path`` of the run into ``dst``; returns the local path."""
        dst.mkdir(parents=True, exist_ok=True)
        return Path(when_unlocked(lambda: self.client.download_artifacts(run_id, path, str(dst))))

    def list_artifacts(self, run_id: str, path: str | None = None) -> list[Any]:
        """The artifacts directly under ``path`` of the run (MLflow ``FileInfo``: ``path``,
        ``is_dir``, ``file_size`` in bytes); empty if there are none."""
        return list(when_unlocked(lambda: self.client.list_artifacts(run_id, path)))

    def last_step(self, run_id: str, key: str) -> int:
        """The largest step logged for metric ``key`` (-1 if none)."""
        history = self.metric_history(run_id, key)
        return max((m.step for m in history), default=-1)

    def log_metrics(self, run_id: str, rows: Iterable[tuple[str, float, int]]) -> None:
        """Log ``(key, value, step)`` rows in batches, stamped now."""
        now = int(time.time() * 1000)
        items = [(k, v, s, now) for k, v, s in rows]
        for i in range(0, len(items), MAX_BATCH):
            self.log_stamped(run_id, items[i : i + MAX_BATCH])

    def log_stamped(self, run_id: str, rows: Sequence[tuple[str, float, int, int]]) -> None:
        """Log ``(key, value, step, timestamp in ms)`` rows (at most :data:`MAX_BATCH`) in one
        call. Sending the same rows again adds nothing (MLflow keeps one of identical rows)."""
        from mlflow.entities import Metric

        items = [Metric(k, float(v), int(t), int(s)) for k, v, s, t in rows]
        when_unlocked(partial(self.client.log_batch, run_id, metrics=items))

    def answers(self, timeout_s: float = 2.0) -> bool:
        """Whether the tracking store answers now (an HTTP server's ``/health`` within
        ``timeout_s`` seconds; a database URL or a local store always counts as answering)."""
        try:
            check_reachable(self.uri, timeout_s)
        except TrackingError:
            return False
        return True


def is_unreachable(error: BaseException) -> bool:
    """Whether ``error`` is MLflow's client giving up on a tracking server that does not
    answer (connection refused or reset, time-outs, 5xx answers after its retries)."""
    text = str(error)
    return text.startswith("API request to") and (
        "failed with" in text or "Max retries exceeded" in text
    )
