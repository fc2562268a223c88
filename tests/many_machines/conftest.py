"""The servers of the many-machine tests (see tests/servers): an MLflow server on PostgreSQL
started once per test session, and a PostgreSQL of a test's own for the tests that stop it."""

import pytest

from tests.servers import (
    Servers,
    create_database,
    start_mlflow,
    start_postgres,
    stop_mlflow,
    stop_postgres,
    unavailable,
)


def _need_psycopg():
    try:
        import psycopg  # noqa: F401
    except ImportError:
        unavailable("psycopg is not installed (pip install -e '.[dev]')")


@pytest.fixture
def postgres():
    """A PostgreSQL of the test's own with an empty database ``optuna``."""
    _need_psycopg()
    server = start_postgres()
    try:
        create_database(server.url, "optuna")
        yield server
    finally:
        stop_postgres(server)


@pytest.fixture(scope="session")
def servers(tmp_path_factory):
    _need_psycopg()
    postgres = start_postgres()
    stem = postgres.url
    try:
        create_database(stem, "mlflow")
        artifacts = tmp_path_factory.mktemp("mlflow") / "artifacts"
        artifacts.mkdir()
        uri, process = start_mlflow(f"{stem}/mlflow", artifacts)
        try:
            yield Servers(stem, uri)
        finally:
            stop_mlflow(process)
    finally:
        stop_postgres(postgres)
