"""A client of a running Dask scheduler (``generate(..., scheduler=ADDRESS)``), connected with a deadline.

A Dask scheduler is trusted with code execution: its messages are unpickled in the client, so it can run any
code in the process that connects to it (and its workers run what clients send). Connect only to a scheduler
you run or trust, over TLS (``tls://`` addresses, with :class:`distributed.Security` or the
``distributed.comm.tls`` settings of the Dask configuration) when the network between is not yours.

Before the ``distributed.Client`` is made, :func:`connect_scheduler` asks the address who it is (Dask's
``identity`` call) within a deadline: an address that does not answer, answers slowly, or answers with bytes
that are not Dask's protocol (whose length header would make Dask allocate exbibytes) is refused with a
``ConnectionError`` naming the address, instead of a hang or an "out of memory".
"""

from __future__ import annotations

import asyncio
from typing import Any

__all__ = ["CONNECT_TIMEOUT", "connect_scheduler", "scheduler_identity"]

#: Seconds to connect to a scheduler and hear it answer (the default of ``distributed.comm.timeouts.connect``).
CONNECT_TIMEOUT = 30.0


async def _identity(address: str, security: Any, timeout: float) -> Any:
    from distributed.comm.core import connect  # optional: the dataset extra (dask[distributed])

    comm = await connect(address, timeout=timeout, **security.get_connection_args("client"))  # type: ignore[no-untyped-call]
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def scheduler_identity(address: str, security: Any = None, timeout: float = CONNECT_TIMEOUT) -> dict[str, Any]:
    """What the Dask server at ``address`` says it is (its ``identity``: ``{"type": "Scheduler", ...}``).

    Parameters
    ----------
    address : str
        ``tcp://host:port``, ``tls://host:port``, ...
    security : distributed.Security, optional
        TLS settings; default ``distributed.Security()``, which reads ``distributed.comm.tls`` of the Dask
        configuration.
    timeout : float
        Seconds [> 0] for connecting and the answer together.

    Raises
    ------
    ConnectionError
        Naming the address: refused, no answer within ``timeout``, or an answer that is not Dask's protocol or
        not a scheduler's.
    """
    import distributed  # optional: the dataset extra (dask[distributed])

    security = distributed.Security() if security is None else security  # type: ignore[no-untyped-call]
    try:
        identity = asyncio.run(asyncio.wait_for(_identity(address, security, timeout), timeout))
    except TimeoutError:
        raise ConnectionError(
            f"scheduler: {address!r} did not answer as a Dask scheduler within {timeout:g} s (a server that is "
            "not Dask's, or one that stalls)"
        ) from None
    except (ValueError, TypeError) as error:  # an unknown protocol, a malformed address
        raise ConnectionError(f"scheduler: cannot connect to {address!r}: {error}") from None
    except OSError as error:
        raise ConnectionError(f"scheduler: cannot connect to the Dask scheduler at {address!r}: {error}") from None
    except Exception as error:  # noqa: BLE001 - bytes that are not Dask's protocol fail in many ways (MemoryError...)
        raise ConnectionError(
            f"scheduler: {address!r} does not speak Dask's protocol ({type(error).__name__} reading its answer): "
            "give the address of a Dask scheduler"
        ) from None
    if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
        kind = identity.get("type") if isinstance(identity, dict) else type(identity).__name__
        raise ConnectionError(f"scheduler: {address!r} is a Dask {kind}, not a scheduler")
    return identity


def connect_scheduler(address: str, security: Any = None, timeout: float = CONNECT_TIMEOUT) -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``, once it answered as one
    (:func:`scheduler_identity`); same arguments and errors."""
    import distributed  # optional: the dataset extra (dask[distributed])

    security = distributed.Security() if security is None else security  # type: ignore[no-untyped-call]
    scheduler_identity(address, security, timeout)
    try:
        return distributed.Client(address, security=security, timeout=timeout)  # type: ignore[no-untyped-call]
    except OSError as error:
        raise ConnectionError(f"scheduler: cannot connect to the Dask scheduler at {address!r}: {error}") from None
