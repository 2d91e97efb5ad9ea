"""The base of every LCM receiver of the hardware interface: decode, check, latch, watch.

Drake's ``LcmSubscriberSystem`` deserializes in C++ and aborts the process on a malformed
message; a hardware station must survive one. So a receiver subscribes a Python handler to its
channel, decodes each message (``lcm_type.decode``), checks it, and drops — with a log line —
whatever fails; the newest good message waits in a buffer until a periodic unrestricted update
latches it into the context's abstract state, with the context time it was latched at. The
``status`` output says how old that is (:class:`stations.hardware.status.ChannelStatus`).

Like Drake's subscriber, the buffer belongs to the system, not to a context. The buses are
pumped by the diagram's ``LcmInterfaceSystem`` (every simulator step) or, before the
simulation, by :func:`stations.hardware.startup.wait_for_first_status`.
"""

from __future__ import annotations

import dataclasses as dc
import logging
from collections.abc import Callable

from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import LeafSystem

from stations.hardware.status import ChannelStatus

logger = logging.getLogger(__name__)

# Malformed messages logged one by one; after that, one line per this many.
LOG_EACH_FIRST = 10
LOG_EVERY = 100


@dc.dataclass(frozen=True)
class Latched:
    """A receiver's abstract state: the newest good message and when it was latched."""

    message: object | None = None
    count: int = 0  # good messages received when this one was latched
    received_time_s: float | None = None  # context time of the latch
    start_time_s: float | None = None  # context time of the receiver's first update

    def __deepcopy__(self, memo) -> Latched:
        # Drake copies abstract state (deepcopy for Python values) around every update; a
        # latched message is never mutated, so every copy may share it.
        return self


class LcmReceiver(LeafSystem):
    """Receives ``lcm_type`` messages on ``channel``; ``check(msg)`` returns None for a usable
    message, else the reason to drop it. Subclasses add outputs computed from
    :meth:`message` (None before the first good message).

    .. pydrake_system::

        name: LcmReceiver
        output_ports:
        - status
    """

    def __init__(
        self,
        channel: str,
        lcm_type: type,
        lcm: DrakeLcmInterface,
        check: Callable[[object], str | None],
        *,
        timeout_s: float,
        poll_period_s: float,
    ):
        super().__init__()
        self.channel = channel
        self.lcm = lcm
        self.timeout_s = timeout_s
        self.num_dropped = 0
        self._type = lcm_type
        self._check = check
        self._pending: object | None = None
        self._pending_count = 0
        self._subscription = lcm.Subscribe(channel, self._on_message)
        self._latched = self.DeclareAbstractState(AbstractValue.Make(Latched()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(poll_period_s, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "status", lambda: AbstractValue.Make(ChannelStatus(channel, False, 0.0, timeout_s)),
            self._calc_status,
            prerequisites_of_calc={self.time_ticket(), self.latched_ticket()},
        )

    # The LCM side (called from HandleSubscriptions).
    def _on_message(self, data: bytes) -> None:
        try:
            msg = self._type.decode(data)
        except Exception as e:  # any undecodable bytes are dropped
            self._drop(f"undecodable {len(data)} bytes ({type(e).__name__}: {e})")
            return
        try:
            reason = self._check(msg)
            prepared = self.prepare(msg) if reason is None else None
        except Exception as e:  # a message that breaks the check is malformed
            reason = f"check failed ({type(e).__name__}: {e})"
        if reason is not None:
            self._drop(reason)
            return
        self._pending = prepared
        self._pending_count += 1

    def prepare(self, msg: object) -> object:
        """What to latch of a checked message (subclasses may normalize it); itself here."""
        return msg

    def _drop(self, reason: str) -> None:
        self.num_dropped += 1
        n = self.num_dropped
        if n <= LOG_EACH_FIRST or n % LOG_EVERY == 0:
            logger.warning("%s: dropped a malformed %s message: %s (%d dropped so far)",
                           self.channel, self._type.__name__, reason, n)

    def has_message(self) -> bool:
        """A good message has arrived (it may not be latched into a context yet)."""
        return self._pending_count > 0

    # The systems side.
    def latched_ticket(self):
        """The dependency ticket of the latched message (for subclass outputs)."""
        return self.abstract_state_ticket(self._latched)

    def latched(self, context) -> Latched:
        return context.get_abstract_state(self._latched).get_value()

    def message(self, context) -> object | None:
        """The newest latched good message, or None before the first."""
        return self.latched(context).message

    def _next(self, context) -> Latched | None:
        old = self.latched(context)
        start = old.start_time_s if old.start_time_s is not None else context.get_time()
        if self._pending_count != old.count:
            return Latched(self._pending, self._pending_count, context.get_time(), start)
        if old.start_time_s is None:
            return dc.replace(old, start_time_s=start)
        return None

    def _update(self, context, state) -> None:
        new = self._next(context)
        if new is not None:
            state.get_mutable_abstract_state(self._latched).set_value(new)

    def latch(self, context) -> None:
        """Latches the newest buffered message into ``context`` now (this system's context)."""
        new = self._next(context)
        if new is not None:
            context.get_mutable_abstract_state(self._latched).set_value(new)

    def channel_status(self, context) -> ChannelStatus:
        """How old the latched message is at the context's time."""
        latched = self.latched(context)
        t = context.get_time()
        since = latched.received_time_s if latched.received_time_s is not None else \
            latched.start_time_s if latched.start_time_s is not None else t
        return ChannelStatus(self.channel, latched.message is not None, max(0.0, t - since),
                             self.timeout_s)

    def _calc_status(self, context, output) -> None:
        output.set_value(self.channel_status(context))
