"""Credentials stay secret: a password in a URI is masked wherever navbench shows or records
the URI (printed lines, error messages, MLflow params, spec files it writes).

Give passwords through the URI on the command line or through the environment
(``MLFLOW_TRACKING_USERNAME`` / ``MLFLOW_TRACKING_PASSWORD`` for MLflow, ``PGPASSWORD`` or
``~/.pgpass`` for PostgreSQL); navbench never writes them anywhere.
"""

from __future__ import annotations

import re
from urllib.parse import urlsplit, urlunsplit

#: What a masked password reads as.
MASK = "***"
_QUERY_SECRET = re.compile(r"(?i)((?:^|[?&;])(?:password|passwd|pwd|secret|token)=)[^&;]*")


#: ``scheme://user:PASSWORD@`` as SQLAlchemy reads it: the password runs to the first ``@``
#: and may hold ``/``, ``?`` and ``#``, where a URL parser would end the host part.
_DATABASE_CREDENTIALS = re.compile(r"^([\w+.-]+://[^:/@?#]*:)([^@]*)@")


def mask_uri(uri: str | None) -> str | None:
    """``uri`` with its password (``scheme://user:PASSWORD@host``, or a ``password=`` query
    parameter) replaced by ``***``; anything else is returned unchanged."""
    if not uri or "://" not in uri:
        return uri
    found = _DATABASE_CREDENTIALS.match(uri)
    if found and any(c in found[2] for c in "/?#"):  # a URL parser would show part of it
        uri = f"{found[1]}{MASK}@{uri[found.end() :]}"
    parts = urlsplit(uri)
    netloc = parts.netloc
    if "@" in netloc:
        credentials, host = netloc.rsplit("@", 1)
        if ":" in credentials:
            user = credentials.split(":", 1)[0]
            netloc = f"{user}:{MASK}@{host}"
    query = _QUERY_SECRET.sub(lambda m: m.group(1) + MASK, parts.query)
    if (netloc, query) == (parts.netloc, parts.query):
        return uri  # nothing secret: exactly as given (urlunsplit would rewrite sqlite:///)
    return urlunsplit((parts.scheme, netloc, parts.path, query, parts.fragment))
