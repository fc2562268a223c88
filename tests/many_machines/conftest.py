"""The servers of the many-machine tests, started once per test session (see tests/servers)."""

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


@pytest.fixture(scope="session")
def servers(tmp_path_factory):
    try:
        import psycopg  # noqa: F401
    except ImportError:
        unavailable("psycopg is not installed (pip install -e '.[dev]')")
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
