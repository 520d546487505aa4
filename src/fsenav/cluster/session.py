"""The Ray session a run works in: a cluster at an address, or a local Ray started for the run.

``fsenav eval --ray [ADDRESS]`` and ``fsenav train --ray [ADDRESS]`` both enter
:func:`ray_session`. ADDRESS is what ``ray start --head`` prints (``HOST:PORT``, 6379 by
default), ``ray://HOST:PORT`` for Ray's client server, ``auto`` for the cluster this node
joined with ``ray start``, or :data:`LOCAL` for a Ray of ``num_cpus`` CPUs started in this
process and stopped with it.

Ray waits for an unreachable head for minutes; :func:`ray_session` first opens a TCP connection
to ``HOST:PORT`` (at most :data:`PROBE_TIMEOUT_S`) so that nothing listening there is a one-line
:class:`ClusterUnreachableError` before anything else happens.

Every node of a cluster needs fsenav installed the same way (``make setup``) and the dataset at
the same path as on the driver: tasks and actors receive paths, not files.
"""

from __future__ import annotations

import contextlib
import logging
import socket
from collections.abc import Iterator
from typing import Final

import ray

from fsenav.core.errors import FsenavError

LOCAL: Final[str] = "local"
"""The ADDRESS of a Ray started for the run on this machine (``--ray`` without a value)."""

PROBE_TIMEOUT_S: Final[float] = 5.0
"""How long the TCP probe of ``HOST:PORT`` waits for the head node, seconds."""


class ClusterUnreachableError(FsenavError):
    """No Ray cluster answers at the given address, or the address is malformed."""


def _host_port(address: str) -> tuple[str, int]:
    """``(host, port)`` of ``HOST:PORT`` or ``ray://HOST:PORT``.

    Raises:
        ClusterUnreachableError: the address has another form.
    """
    bare = address.removeprefix("ray://")
    host, sep, port = bare.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ClusterUnreachableError(
            f"Ray address {address!r}: expected HOST:PORT (as `ray start --head` prints), "
            f"ray://HOST:PORT, auto or {LOCAL}"
        )
    return host.strip("[]"), int(port)


def probe(address: str, timeout_s: float = PROBE_TIMEOUT_S) -> None:
    """Check that something accepts TCP connections at ``address`` (``[ray://]HOST:PORT``).

    Raises:
        ClusterUnreachableError: malformed, refused, unknown host or no answer in ``timeout_s``.
    """
    host, port = _host_port(address)
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            pass
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise ClusterUnreachableError(
            f"no Ray cluster at {address} ({reason}); start one with `ray start --head` and "
            f"pass the address it prints, or --ray alone for a local Ray"
        ) from None


@contextlib.contextmanager
def ray_session(address: str = LOCAL, num_cpus: int | None = None) -> Iterator[None]:
    """Connect to the Ray cluster at ``address`` (or start a local one) for the ``with`` block.

    Args:
        address: ``HOST:PORT``, ``ray://HOST:PORT``, ``auto`` or :data:`LOCAL`.
        num_cpus: CPUs of a local Ray (None: all of this machine's); a cluster's CPUs are its
            own and this is ignored.

    A session already open in this process (``ray.init`` by the caller, e.g. a notebook or a
    test) is used as it is and left open; a session opened here is shut down on leaving.

    Raises:
        ClusterUnreachableError: nothing answers at ``address``.
    """
    if ray.is_initialized():
        yield
        return
    if address == LOCAL:
        ray.init(  # "local": a new Ray even where one started by `ray start` runs
            address=LOCAL,
            num_cpus=num_cpus,
            include_dashboard=False,
            logging_level=logging.WARNING,
        )
    else:
        if address != "auto":
            probe(address)
        try:
            ray.init(address=address, logging_level=logging.WARNING)
        except ConnectionError as err:
            first = str(err).strip().splitlines()[0] if str(err).strip() else "refused"
            raise ClusterUnreachableError(f"no Ray cluster at {address}: {first}") from None
    try:
        yield
    finally:
        ray.shutdown()
