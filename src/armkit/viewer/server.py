"""The viser server under a view: where it listens, and what the page may ask of it.

Safety rules, each enforced here and tested in ``tests/test_view.py``:

- It listens on ``127.0.0.1`` unless asked otherwise; any other address gets a
  :class:`ViewerWarning` that anyone who can reach it on that network sees the view and
  moves the arm.
- A port asked for that is taken is an :class:`~armkit.InputError` naming it; with no port
  asked for, the first free one from :data:`DEFAULT_PORT` up is taken.
- viser's share tunnel (a public URL through a server outside this machine) is refused:
  the page's share button is hidden and a request for it from the page does nothing.
- The server serves viser's own page and nothing else: the robot's meshes are read here,
  by armkit, from the files its URDF names, and sent over the websocket. What the page
  sends back is GUI values and drags, which the panel checks before use
  (:mod:`armkit.viewer.panel`).
"""

from __future__ import annotations

import contextlib
import errno
import io
import ipaddress
import os
import socket
import warnings
from typing import Any

from ..errors import ArmkitError, InputError, brief

#: The first port tried when none is asked for (viser's own default).
DEFAULT_PORT = 8080

INSTALL = "pip install 'armkit[view]'"


class ViewerWarning(UserWarning):
    """The view listens where others can reach it, or part of the robot is not drawn as
    its file says (a mesh that cannot be read is drawn as a box)."""


class MissingViewerError(ArmkitError, ImportError):
    """The browser view needs the optional extra ``view`` (viser)."""


def import_viser() -> Any:
    """The ``viser`` module, or a :class:`MissingViewerError` saying how to install it."""
    try:
        import viser
    except ImportError:
        raise MissingViewerError(
            f"the browser view needs viser, which is not installed: {INSTALL}"
        ) from None
    return viser


def check_host(host: Any) -> str:
    if not isinstance(host, str) or not host.strip() or len(host) > 255:
        raise InputError(
            f"host must be an address or a host name (a string), e.g. '127.0.0.1'; got "
            f"{brief(host)}"
        )
    return host


def warn_if_exposed(host: str, stacklevel: int = 2) -> None:
    """A :class:`ViewerWarning` when ``host`` is not this machine's loopback."""
    if not _loopback(host):
        warnings.warn(
            f"the view listens on {host}: anyone who can reach this machine there can see "
            "it and move the arm (leave --host out to keep it on this machine, 127.0.0.1)",
            ViewerWarning,
            stacklevel=stacklevel + 1,
        )


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_port(port: Any) -> int | None:
    if port is None:
        return None
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise InputError(f"port must be an integer 0..65535 (0: any free one); got {brief(port)}")
    return int(port)


def _bind(host: str, port: int) -> OSError | None:
    """Try to listen on ``host:port``; the error, or None when it is free."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except OSError as e:
        return e
    for family, kind, proto, _, addr in infos:
        with socket.socket(family, kind, proto) as s:
            if os.name == "posix":  # as asyncio's server does
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind(addr)
            except OSError as e:
                return e
    return None


def start(host: str, port: int | None, label: str) -> Any:
    """A running ``viser.ViserServer`` on ``host:port`` (the first free port from
    :data:`DEFAULT_PORT` when ``port`` is None), quiet, its share tunnel refused."""
    viser = import_viser()
    error = _bind(host, 0)
    if error is not None:
        raise InputError(f"cannot listen on {host}: {error.strerror or error}")
    warn_if_exposed(host, stacklevel=4)
    if port not in (None, 0):
        error = _bind(host, port)
        if error is not None and error.errno == errno.EADDRINUSE:
            raise _in_use(host, port)
        if error is not None:
            raise InputError(f"cannot listen on {host}:{port}: {error.strerror or error}")
    probe = DEFAULT_PORT if port is None else port
    with quiet():
        server = viser.ViserServer(host=host, port=probe, label=label, verbose=False)
    if port not in (None, 0) and server.get_port() != port:  # taken in the meantime
        stop(server)
        raise _in_use(host, port)
    _refuse_share_tunnel(server)
    server.gui.configure_theme(show_share_button=False, control_width="medium")
    return server


def _in_use(host: str, port: int) -> InputError:
    return InputError(
        f"port {port} on {host} is in use (another view, or another server): give another "
        "port, or none to take the next free one"
    )


def _refuse_share_tunnel(server: Any) -> None:
    """The page's share request (``ShareUrlRequest``) calls the server's
    ``request_share_url``, which would open a public tunnel: here it does nothing."""

    def refused(*args: Any, **kwargs: Any) -> None:
        return None

    server.request_share_url = refused
    server.disconnect_share_url = refused


def stop(server: Any) -> None:
    with quiet():
        server.stop()


@contextlib.contextmanager
def quiet() -> Any:
    """viser prints a banner on start and a line on stop (to stdout): not ours to print."""
    with contextlib.redirect_stdout(io.StringIO()):
        yield
