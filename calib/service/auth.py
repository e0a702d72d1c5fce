"""Bearer tokens: made once, shown once, stored as their sha256.

A token is 32 random bytes (``secrets.token_urlsafe``): with that much entropy a plain sha256
is a safe password hash (no dictionary to guess from), and it lets a request's user be found
by one indexed look-up. Roles: ``read`` browses, ``upload`` also uploads and starts jobs.
"""

from __future__ import annotations

import hashlib
import re
import secrets

from calib.errors import CalibError
from calib.service.database import ROLES, ServiceDB, User

TOKEN_BYTES = 32
USER_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._@-]{0,63}")


def token_hash(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def new_user(db: ServiceDB, name: str, role: str) -> str:
    """Add a user; returns the token (the only time it exists in clear)."""
    if not USER_NAME.fullmatch(name):
        raise CalibError(f"user name '{name}': expected 1-64 letters, digits, '.', '_', '@' or '-'")
    if role not in ROLES:
        raise CalibError(f"--role {role}: expected one of {', '.join(ROLES)}")
    token = secrets.token_urlsafe(TOKEN_BYTES)
    db.add_user(name, role, token_hash(token))
    return token


def authenticate(db: ServiceDB, header: str | None) -> User | None:
    """The user of an ``Authorization: Bearer TOKEN`` header (or a bare token), else None."""
    if not header:
        return None
    scheme, _, token = header.strip().partition(" ")
    if token and scheme.lower() != "bearer":
        return None
    token = (token or scheme).strip()
    if not token or len(token) > 256:
        return None
    return db.user_by_token_hash(token_hash(token))
