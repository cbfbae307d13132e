"""Who may talk to the studio, and what a request body may hold.

The studio is a local web server without a login, so it answers only its own page:

* **Host check** (every request): the ``Host`` header must name the studio itself
  (``127.0.0.1:<port>``, ``localhost:<port>`` or ``[::1]:<port>``, or an explicit list given to
  :func:`airdrop.studio.create_app`); anything else is HTTP 400.  A web page whose domain name
  an attacker points at 127.0.0.1 (DNS rebinding) sends its own name as ``Host`` and is refused.
* **State-changing requests** (``POST``, ``PUT``, ``PATCH``, ``DELETE``) need the per-launch
  token the page finds in its ``<meta name="airdrop-token">`` tag, in the header
  ``X-Airdrop-Token`` (as Jupyter does); an ``Origin`` header, when sent, must be the studio's
  own origin.  Both refusals are HTTP 403.  A plain HTML form on another site can neither set
  that header nor read the token, so it cannot save files or start runs.
* **JSON bodies** must be sent as ``Content-Type: application/json`` (HTTP 415 otherwise), at
  most :data:`MAX_JSON_BYTES` long (413), nested at most :data:`MAX_JSON_DEPTH` deep, with
  finite numbers that fit in 64 bits (400 otherwise, naming where the number is).
"""

from __future__ import annotations

import json
import math
import re
import secrets

from .messages import PageError

#: Largest JSON request body [bytes] (a scenario with many drawn polygons is a few hundred kB).
MAX_JSON_BYTES = 4 * 1024 * 1024
#: Deepest nesting of objects and arrays a JSON body may have (a scenario needs 6).
MAX_JSON_DEPTH = 32
#: Largest magnitude of a JSON integer (int64).
MAX_JSON_INT = 2**63 - 1
#: Header carrying the per-launch token.
TOKEN_HEADER = "x-airdrop-token"
#: Loopback host names the studio answers to.
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
UNSAFE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})


class RequestRefused(PageError):
    """A request the studio does not answer; ``status`` is its HTTP code."""

    def __init__(self, field: str, value, allowed: str, status: int, *, message=None):
        super().__init__(field, value, allowed, message=message)
        self.status = status

    def __reduce__(self):
        return (type(self), (self.field, self.value, self.allowed, self.status))


def new_token() -> str:
    """A fresh per-launch token (256 random bits, URL-safe text)."""
    return secrets.token_urlsafe(32)


def _host_port(host: str) -> tuple[str, str | None]:
    m = re.fullmatch(r"(\[[0-9a-fA-F:.]+\]|[^:\[\]]+)(?::(\d+))?", host)
    if not m:
        return host, None
    return m.group(1).lower(), m.group(2)


class Guard:
    """The checks of one studio application.

    Parameters
    ----------
    token : str
        The per-launch token state-changing requests must carry.
    port : int, optional
        The port the studio listens on: ``Host`` must then carry exactly it.  Without it any
        port of a loopback name is accepted (the name is what DNS rebinding cannot fake).
    allowed_hosts : sequence of str, optional
        Exact ``Host`` values to accept instead of the loopback names (tests, ``--host``).
    """

    def __init__(self, token: str, port: int | None = None, allowed_hosts=None):
        self.token = token
        self.port = None if port is None else int(port)
        self.allowed_hosts = None if allowed_hosts is None else {h.lower() for h in
                                                                  allowed_hosts}

    def host_ok(self, host: str | None) -> bool:
        if not host:
            return False
        host = host.strip().lower()
        if self.allowed_hosts is not None:
            return host in self.allowed_hosts
        name, port = _host_port(host)
        if name not in LOOPBACK_NAMES:
            return False
        return self.port is None or port == str(self.port)

    def check(self, method: str, headers) -> None:
        """Raise :class:`RequestRefused` for a request the studio must not answer."""
        host = headers.get("host")
        if not self.host_ok(host):
            raise RequestRefused("Host", host, "this studio answers only requests addressed "
                                 "to itself (open the address it printed)", 400,
                                 message="This studio answers only requests addressed to its "
                                 "own address (open the address it printed)")
        if method.upper() not in UNSAFE_METHODS:
            return
        origin = headers.get("origin")
        if origin is not None and origin.strip().lower() != f"http://{host.strip().lower()}":
            raise RequestRefused("Origin", origin, "must be the studio's own page", 403,
                                 message="Refused: the request did not come from the studio's "
                                 "own page")
        token = headers.get(TOKEN_HEADER) or ""
        if not secrets.compare_digest(token.encode("utf-8", "replace"),
                                      self.token.encode("utf-8")):
            raise RequestRefused("X-Airdrop-Token", None, "must be the token of this launch",
                                 403, message="Refused: the request does not carry this "
                                 "launch's token (reload the page)")


class _Big:
    """A JSON number that does not fit: kept as text until its place is known."""

    def __init__(self, text: str):
        self.text = text


def _float(text: str):
    v = float(text)
    return v if math.isfinite(v) else _Big(text)


def _int(text: str):
    if len(text.lstrip("-")) > 19:
        return _Big(text)
    v = int(text)
    return v if abs(v) <= MAX_JSON_INT else _Big(text)


def _constant(text: str):
    return _Big(text)  # NaN, Infinity, -Infinity


def _where(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "body"


def _walk(value, field: str) -> None:
    """Refuse nesting deeper than MAX_JSON_DEPTH and numbers that did not fit (iteratively)."""
    stack = [(value, (), 0)]
    while stack:
        v, path, depth = stack.pop()
        if isinstance(v, _Big):
            raise PageError(_where(path), v.text[:40], "must be a finite number of at most "
                             "64 bits", message=f"The number at {_where(path)} is too large "
                             "(numbers must be finite and fit in 64 bits)")
        if isinstance(v, (dict, list)):
            if depth >= MAX_JSON_DEPTH:
                raise PageError(field, None, f"nested at most {MAX_JSON_DEPTH} deep",
                                 message=f"The request is nested too deeply (at most "
                                 f"{MAX_JSON_DEPTH} levels)")
            items = v.items() if isinstance(v, dict) else enumerate(v)
            stack.extend((x, path + (k,), depth + 1) for k, x in items)


def parse_json_body(raw: bytes, field: str = "body"):
    """Decode a JSON request body with the limits above; bad input raises
    :class:`~airdrop.studio.messages.PageError` (HTTP 400)."""
    try:
        text = raw.decode("utf-8")
        data = json.loads(text or "null", parse_float=_float, parse_int=_int,
                          parse_constant=_constant)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        where = f" at line {exc.lineno} column {exc.colno}" if hasattr(exc, "lineno") else ""
        raise PageError(field, None, "must be a JSON object",
                         message=f"The request is not valid JSON{where}") from None
    except RecursionError:
        raise PageError(field, None, f"nested at most {MAX_JSON_DEPTH} deep",
                         message=f"The request is nested too deeply (at most {MAX_JSON_DEPTH} "
                         "levels)") from None
    except ValueError:  # an integer too long for Python to convert
        raise PageError(field, None, "must hold numbers of at most 64 bits",
                         message="A number in the request is too large (numbers must be "
                         "finite and fit in 64 bits)") from None
    _walk(data, field)
    return data


def is_json(content_type: str | None) -> bool:
    """True for ``application/json`` (with or without parameters such as ``charset``)."""
    return (content_type or "").split(";")[0].strip().lower() == "application/json"
