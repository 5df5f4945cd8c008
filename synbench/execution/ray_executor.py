"""The Ray executor: cells as Ray streaming-generator tasks whose messages come back to the driver.

Each cell is one task (``num_returns="streaming"``) holding ``job.num_threads`` CPUs. The task runs
the cell and *yields* every message it emits (each checkpoint's rows with its rollout and model files,
as soon as it is evaluated); ``synbench run`` iterates the tasks' streams and alone writes the store.
No node needs to see ``--out``, and no node but the driver's opens the database.

Why streaming generators and not an actor that collects results: the messages then arrive in the very
process that owns the store, in order per cell, through Ray's object transfer, with no second stateful
process to place, restart or lose. The price: Ray Client (``ray://`` addresses) cannot stream
generators, so ``synbench run`` must run on a node of the cluster (or be submitted with ``ray job
submit``); a ``ray://`` address is refused with that advice.

Faults. The tasks run with ``max_retries=0`` and this executor retries a lost cell itself, from its
start: Ray's own retry of a streaming generator replays it and hands on only the items past those
already consumed, which splices two trainings of one cell whenever training is not bit-for-bit
deterministic (another node's CPU). A cell whose worker or node died (or whose result object was lost)
is reported as :class:`~synbench.execution.executors.AttemptLost`, cancelled, and submitted again, up to
:data:`MAX_ATTEMPTS` attempts; its next attempt's ``CellStarted`` discards what the lost one stored. A
task whose code raised (not a lost worker) fails its cell without a retry.

Connecting: without ``RAY_ADDRESS`` (or with ``RAY_ADDRESS=local``) a local Ray instance is started
(``address="local"``: never the cluster that ``ray start`` last recorded in Ray's temp directory);
with ``RAY_ADDRESS=HOST:PORT`` (or ``auto``) the address is checked with a TCP connection of at most
:data:`CONNECT_TIMEOUT_SECONDS` before ``ray.init``, so an unreachable cluster is one line, exit 2,
before anything is written.
"""

from __future__ import annotations

import contextlib
import os
import queue
import socket
import threading
from collections import deque
from collections.abc import Callable, Iterator
from typing import Any

from synbench.errors import DependencyNotInstalled, ExecutorUnavailable
from synbench.execution.executors import AttemptLost, Deliver, register_stopper

MAX_ATTEMPTS = 3
"""Attempts of one cell when its worker or node is lost (as Ray's default ``max_retries=3`` allows 4)."""

CONNECT_TIMEOUT_SECONDS = 10.0
"""How long the reachability check of ``RAY_ADDRESS`` waits for a TCP connection."""

_INIT_OPTIONS = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise DependencyNotInstalled(
            'the ray executor needs Ray: run `pip install "synbench[ray]"`'
        ) from None
    return ray


def ray_address() -> str | None:
    """The cluster ``RAY_ADDRESS`` names, or ``None`` for a local Ray instance (unset, empty, ``local``)."""
    address = os.environ.get("RAY_ADDRESS", "").strip()
    return None if address in ("", "local") else address


def check_reachable(address: str) -> None:
    """Refuse, in one line and within :data:`CONNECT_TIMEOUT_SECONDS`, a ``RAY_ADDRESS`` nobody answers at.

    Raises:
        ExecutorUnavailable: a ``ray://`` address, an address that is not ``HOST:PORT`` or ``auto``, or
            one where no TCP connection can be made.
    """
    advice = "start the cluster (`ray start --head`), fix RAY_ADDRESS, or unset it to run on a local Ray"
    if address.startswith("ray://"):
        raise ExecutorUnavailable(
            f"RAY_ADDRESS={address}: a Ray Client address, over which Ray cannot stream results back; run "
            f"synbench run on a node of the cluster with RAY_ADDRESS=HEAD_IP:6379 (or submit it with "
            f"`ray job submit`)"
        )
    resolved = address
    if address == "auto":
        try:
            from ray._private.services import canonicalize_bootstrap_address

            resolved = canonicalize_bootstrap_address("auto") or ""
        except ImportError:  # pragma: no cover - a Ray without this helper: let ray.init decide
            return
        except Exception as exc:
            raise ExecutorUnavailable(
                f"RAY_ADDRESS=auto: no running Ray cluster found ({_first_line(exc)}); {advice}"
            ) from None
    host, _, port = resolved.rpartition(":")
    if not host or not port.isdigit():
        raise ExecutorUnavailable(
            f"RAY_ADDRESS={address}: neither HOST:PORT (e.g. 10.0.0.1:6379) nor auto; {advice}"
        )
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_SECONDS).close()
    except OSError as exc:
        why = "timed out" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise ExecutorUnavailable(
            f"RAY_ADDRESS={address}: no Ray cluster answers at {resolved} ({why}); {advice}"
        ) from None


def _ray_cell_stream(function: Callable[[Any, Deliver], None], item: Any) -> Iterator[Any]:
    """Inside a Ray task: run ``function(item, emit)`` on a thread and yield each message as it is emitted.

    ``function`` calls ``emit`` from deep inside training (a checkpoint callback), so it cannot yield
    itself; a small queue hands the messages to this generator (and holds training back while two are
    not yet taken by Ray).
    """
    channel: queue.Queue = queue.Queue(maxsize=2)
    end = object()
    failure: list[BaseException] = []

    def work() -> None:
        try:
            function(item, channel.put)
        except BaseException as exc:  # re-raised in the task below, where Ray reports it
            failure.append(exc)
        finally:
            channel.put(end)

    threading.Thread(target=work, daemon=True, name="synbench-cell").start()
    while (message := channel.get()) is not end:
        yield message
    if failure:
        raise failure[0]


def _first_line(exc: BaseException) -> str:
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}"[:300]


class RayExecutor:
    """Runs cells as Ray tasks, on a local Ray instance or the cluster named by ``RAY_ADDRESS``.

    At most ``workers`` cells are in flight at once. On an interrupt (Ctrl-C, SIGTERM:
    :func:`synbench.execution.executors.stop_all`), an error or an early close, every task in flight is
    cancelled with ``ray.cancel(force=True)``, and a Ray instance that this executor started is shut down.
    Needs the ``ray`` extra: ``pip install "synbench[ray]"``.
    """

    name = "ray"
    description = "Ray tasks: a local Ray instance, or the cluster at RAY_ADDRESS (results stream back)"

    @contextlib.contextmanager
    def session(self) -> Iterator[None]:
        """Connect to Ray (or start a local instance) for the ``with`` block; a no-op if connected.

        Raises:
            ExecutorUnavailable: no cluster answers at ``RAY_ADDRESS`` (see :func:`check_reachable`), or
                ``ray.init`` failed (its reason in one line).
            DependencyNotInstalled: Ray is not installed.
        """
        ray = _import_ray()
        if ray.is_initialized():
            yield
            return
        if os.environ.get("RAY_ADDRESS") == "":  # Ray rejects an empty address; empty means "local"
            del os.environ["RAY_ADDRESS"]
        address = ray_address()
        if address is not None:
            check_reachable(address)
        try:
            ray.init(address=address or "local", **_INIT_OPTIONS)
        except Exception as exc:
            where = f"the Ray cluster at RAY_ADDRESS={address}" if address else "a local Ray instance"
            raise ExecutorUnavailable(f"cannot start or reach {where}: {_first_line(exc)}") from None

        def stop() -> None:
            if ray.is_initialized():
                ray.shutdown()

        unregister = register_stopper(stop)
        try:
            yield
        finally:
            unregister()
            stop()

    def stream(
        self, function: Callable[[Any, Deliver], None], items: list[Any], workers: int, deliver: Deliver
    ) -> None:
        """Run ``function(item, emit)`` for every item as a streaming task; messages go to ``deliver``.

        Lost attempts are retried as the module docstring says. An exception of ``deliver`` cancels
        every task in flight and propagates.
        """
        ray = _import_ray()
        with self.session():
            remote = ray.remote(_ray_cell_stream)
            waiting = deque((item, 1) for item in items)
            running: dict[Any, tuple[Any, int]] = {}

            def stop() -> None:
                for generator in list(running):
                    with contextlib.suppress(Exception):  # already finished or gone
                        ray.cancel(generator, force=True)

            unregister = register_stopper(stop)
            try:
                while waiting or running:
                    while waiting and len(running) < max(1, workers):
                        item, attempt = waiting.popleft()
                        cpus = max(1, int(getattr(item, "num_threads", 1)))
                        task = remote.options(num_cpus=cpus, num_returns="streaming", max_retries=0)
                        running[task.remote(function, item)] = (item, attempt)
                    ready, _ = ray.wait(list(running), num_returns=1, timeout=1.0)
                    for generator in ready:
                        self._take(ray, generator, running, waiting, deliver)
            finally:  # normal end, an error, KeyboardInterrupt
                unregister()
                stop()

    @staticmethod
    def _take(ray: Any, generator: Any, running: dict, waiting: deque, deliver: Deliver) -> None:
        """Deliver the next message of one task's stream, or handle its end or its loss."""
        item, attempt = running[generator]
        try:
            message = ray.get(next(generator))
        except StopIteration:
            del running[generator]
            return
        except ray.exceptions.RayTaskError as exc:  # the task's own code raised: no retry
            del running[generator]
            deliver(AttemptLost(item, f"its Ray task failed: {_first_line(exc)}", retrying=False))
            return
        except ray.exceptions.RayError as exc:  # a worker or node lost, an object lost
            del running[generator]
            with contextlib.suppress(Exception):
                ray.cancel(generator, force=True)
            retrying = attempt < MAX_ATTEMPTS
            reason = f"its Ray worker was lost (attempt {attempt} of {MAX_ATTEMPTS}): {_first_line(exc)}"
            deliver(AttemptLost(item, reason, retrying=retrying))
            if retrying:
                waiting.appendleft((item, attempt + 1))
            return
        deliver(message)

    def map(self, function: Callable[[Any], Any], items: list[Any], workers: int) -> Iterator[Any]:
        """Apply ``function`` to each item as a plain Ray task; yield results in completion order."""
        ray = _import_ray()
        with self.session():
            pending: list[Any] = []

            def stop() -> None:
                for ref in list(pending):
                    with contextlib.suppress(Exception):  # already finished or gone
                        ray.cancel(ref, force=True)

            unregister = register_stopper(stop)
            waiting = list(items)
            try:
                while waiting or pending:
                    while waiting and len(pending) < max(1, workers):
                        item = waiting.pop(0)
                        cpus = max(1, int(getattr(item, "num_threads", 1)))
                        pending.append(ray.remote(num_cpus=cpus)(function).remote(item))
                    done, rest = ray.wait(pending, num_returns=1)
                    pending[:] = rest
                    yield ray.get(done[0])
            finally:  # normal end, an error, KeyboardInterrupt, or the consumer closed the generator
                unregister()
                stop()
