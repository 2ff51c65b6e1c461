"""Where a sweep's jobs run: local worker processes (joblib), or Ray tasks on a local
instance (loopback only, no dashboard) or on a cluster at ``--address`` (checked to answer
as a gRPC server first). Each backend yields ``(job, metrics)`` as runs finish."""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator
from pathlib import Path

from diva.errors import InvalidInputError
from diva.study import parallel
from diva.study.runs.jobs import StoredJob


def _local(jobs: list[StoredJob], n_jobs: int) -> Iterator[tuple[StoredJob, dict]]:
    from joblib import delayed

    def run(job):
        return job, job.run()

    yield from parallel((delayed(run)(job) for job in jobs), n_jobs, ordered=False)


_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """Raises `InvalidInputError` unless `address` is ``host:port`` or ``ray://host:port``
    and a gRPC server (Ray's GCS or its client server) answers there within `timeout`
    seconds: Ray itself retries a silent or foreign server for minutes. The check opens an
    HTTP/2 connection and waits for the server's SETTINGS frame, as every gRPC server sends
    one first."""
    target = address.removeprefix("ray://")
    host, sep, port = target.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")  # [::1]:6379
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InvalidInputError(f"--address must be host:port or ray://host:port (the Ray "
                                f"head's GCS or client port), got {address!r}")
    where = f"--address {address}"
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as connection:
            connection.sendall(_HTTP2_PREFACE)
            frame = connection.recv(9)
    except TimeoutError:
        raise InvalidInputError(f"{where}: the server there does not answer as a Ray (gRPC) "
                                f"server within {timeout:g} s") from None
    except OSError as error:
        raise InvalidInputError(f"{where}: no Ray cluster answers there "
                                f"({error.strerror or error})") from None
    if len(frame) < 9 or frame[3] != 4:  # an HTTP/2 frame header of type SETTINGS
        raise InvalidInputError(f"{where}: the server there is not a Ray (gRPC) server")


def _runtime_env() -> dict | None:
    """Ships this diva-rl to a cluster's workers (Ray's ``py_modules``) when it is a
    regular install, one folder holding every subpackage; an editable install maps its
    subpackages to separate folders, so the nodes then need diva-rl installed."""
    import sys

    import diva
    import diva.tasks
    import diva.viz

    root = Path(diva.__file__).parent
    if all(Path(m.__file__).parent.parent == root for m in (diva.tasks, diva.viz)):
        return {"py_modules": [str(root)]}
    print("diva: editable install: the cluster's nodes need diva-rl installed "
          "(pip install diva-rl on each)", file=sys.stderr)
    return None


# Ray serves its gRPC ports on every interface unless its node address is loopback, and it
# takes loopback only where its "clusters" switch is off (the default on macOS and
# Windows). A local instance serves this machine alone, so nothing of it should listen
# beyond: the switch is turned off while it starts (its processes inherit it).
_RAY_CLUSTER_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _init_local_ray(ray, n_jobs: int) -> None:
    """Starts a local Ray instance listening on loopback only, without its dashboard."""
    try:  # the switch as Ray read it at import (2.60-2.61); the address check below holds
        from ray._private import ray_constants  # whether or not a later Ray keeps it
    except ImportError:
        ray_constants = None
    previous = (os.environ.get(_RAY_CLUSTER_SWITCH),
                getattr(ray_constants, "ENABLE_RAY_CLUSTER", None))
    os.environ[_RAY_CLUSTER_SWITCH] = "0"
    if previous[1] is not None:
        ray_constants.ENABLE_RAY_CLUSTER = False  # read when the node address is chosen
    try:
        # address="local": a new instance, whatever RAY_ADDRESS says (ray.init would join
        # the cluster it names, unchecked; --address is the way to join one).
        ray.init(address="local", num_cpus=None if n_jobs < 1 else n_jobs,
                 include_dashboard=False, log_to_driver=False)
    finally:
        if previous[0] is None:
            os.environ.pop(_RAY_CLUSTER_SWITCH)
        else:
            os.environ[_RAY_CLUSTER_SWITCH] = previous[0]
        if previous[1] is not None:
            ray_constants.ENABLE_RAY_CLUSTER = previous[1]
    node = ray.util.get_node_ip_address()
    if node not in ("127.0.0.1", "::1"):
        ray.shutdown()
        raise InvalidInputError(f"the local Ray instance chose the node address {node}, "
                                "not loopback; refusing to run on it")


def _run(job) -> dict:
    return job.run()


def _ray(jobs: list[StoredJob], address: str | None,
         n_jobs: int) -> Iterator[tuple[StoredJob, dict]]:
    try:
        import ray
    except ImportError:
        raise InvalidInputError(
            "--backend ray needs Ray: pip install 'diva-rl[cluster]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False, runtime_env=_runtime_env())
        else:
            _init_local_ray(ray, n_jobs)
    remote = ray.remote(_run)
    try:
        pending = {remote.remote(job): job for job in jobs}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), ray.get(ref)
    finally:
        if started_here:
            ray.shutdown()

