"""A real PostgreSQL and a real ``mlflow server`` on loopback, for the many-machine tests.

PostgreSQL runs from Debian's packages (``.ci/run`` installs them) as the ``postgres`` user on
a data folder the test owns (it refuses to run as root), listening on 127.0.0.1 only. The
MLflow tracking server keeps its runs in that PostgreSQL and serves artifacts from a folder of
the test. Both stop when the test session ends. Outside CI a machine without them skips these
tests with the reason; in CI (``NAVBENCH_CI=1``) they must run.
"""

from __future__ import annotations

import contextlib
import glob
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import pytest


@dataclass
class Servers:
    """Where the servers listen: ``postgres`` (a SQLAlchemy URL stem without a database) and
    ``mlflow`` (the tracking URI)."""

    postgres: str
    mlflow: str

    def database(self, name: str) -> str:
        """The URL of database ``name`` (created on first use)."""
        return f"{self.postgres}/{name}"


def free_port() -> int:
    """A TCP port free on 127.0.0.1 right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def unavailable(reason: str) -> None:
    """Skip outside CI; fail in CI (the many-machine tests must run there)."""
    if os.environ.get("NAVBENCH_CI") == "1":
        pytest.fail(f"CI needs the servers: {reason}")
    pytest.skip(reason)


def _pg_bin(name: str) -> str | None:
    found = sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"))
    return found[-1] if found else shutil.which(name)


def _as_postgres(command: list[str], **kwargs: object) -> subprocess.CompletedProcess[str]:
    """Run ``command`` as the ``postgres`` user when we are root (PostgreSQL refuses root)."""
    if os.geteuid() == 0:
        command = ["runuser", "-u", "postgres", "--", *command]
    return subprocess.run(command, check=True, capture_output=True, text=True, **kwargs)  # type: ignore[call-overload]


@dataclass
class Postgres:
    """A PostgreSQL server of the tests: its URL stem and data folder (under /tmp: the
    ``postgres`` user cannot enter pytest's folders)."""

    url: str
    folder: Path

    @property
    def _ctl(self) -> list[str]:
        return [str(_pg_bin("pg_ctl")), "-D", str(self.folder / "data")]

    def start(self) -> None:
        """Start the server on its port (127.0.0.1 only); returns once it accepts connections."""
        port = self.url.rsplit(":", 1)[1]
        options = f"-h 127.0.0.1 -p {port} -k {self.folder / 'data'} -c fsync=off"
        _as_postgres([*self._ctl, "-o", options, "-l", str(self.folder / "log"), "-w", "start"])

    def stop(self) -> None:
        """Stop the server at once (clients' connections are cut)."""
        _as_postgres([*self._ctl, "-m", "fast", "-w", "stop"])


def start_postgres() -> Postgres:
    """Start PostgreSQL on a fresh data folder of its own; returns it."""
    initdb = _pg_bin("initdb")
    if initdb is None or _pg_bin("pg_ctl") is None:
        unavailable("PostgreSQL is not installed (apt-get install postgresql)")
    folder = Path(tempfile.mkdtemp(prefix="navbench-postgres-"))
    data = folder / "data"
    data.mkdir()
    if os.geteuid() == 0:
        shutil.chown(folder, "postgres")
        shutil.chown(data, "postgres")
    _as_postgres([str(initdb), "-D", str(data), "-A", "trust", "-U", "postgres", "--no-sync"])
    server = Postgres(f"postgresql+psycopg://postgres@127.0.0.1:{free_port()}", folder)
    server.start()
    return server


def stop_postgres(server: Postgres) -> None:
    """Stop a server :func:`start_postgres` started and remove its folder."""
    try:
        server.stop()
    finally:
        shutil.rmtree(server.folder, ignore_errors=True)


def create_database(url_stem: str, name: str) -> None:
    """Create database ``name`` on the server at ``url_stem``."""
    import psycopg

    plain = url_stem.replace("postgresql+psycopg://", "postgresql://")
    with psycopg.connect(f"{plain}/postgres", autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')


def start_mlflow(
    backend: str, artifacts: Path, port: int | None = None
) -> tuple[str, subprocess.Popen[str]]:
    """Start ``mlflow server`` on ``backend`` serving ``artifacts`` (on ``port``, default a
    free one); returns its URI and process once it answers ``/health``."""
    port = port or free_port()
    mlflow = str(Path(sys.executable).with_name("mlflow"))
    command = [
        mlflow, "server", "--backend-store-uri", backend,
        "--artifacts-destination", artifacts.resolve().as_uri(), "--serve-artifacts",
        "--host", "127.0.0.1", "--port", str(port), "--workers", "1",
    ]  # fmt: skip
    log = open(artifacts.parent / "mlflow-server.log", "a")  # noqa: SIM115 (lives with the server)
    process = subprocess.Popen(  # its own process group: stop_mlflow ends its workers too
        command, stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True
    )
    uri = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if process.poll() is not None:
            tail = (artifacts.parent / "mlflow-server.log").read_text()[-2000:]
            raise RuntimeError(f"mlflow server exited: {tail}")
        try:
            with urllib.request.urlopen(f"{uri}/health", timeout=2) as answer:
                if answer.status == 200:
                    return uri, process
        except OSError:
            time.sleep(0.5)
    stop_mlflow(process)
    raise RuntimeError("mlflow server did not answer /health within 180 s")


def stop_mlflow(process: subprocess.Popen[str]) -> None:
    """Stop the server and every process it started."""
    import signal

    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGTERM)
    try:
        process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
