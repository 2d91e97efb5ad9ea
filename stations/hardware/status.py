"""How fresh the station's hardware data is: per LCM channel, and for the whole station."""

from __future__ import annotations

import dataclasses as dc

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem


@dc.dataclass(frozen=True)
class ChannelStatus:
    """One status channel at one instant.

    ``age_s`` is the time since its last good message or, before the first one, since the
    receiver started; the channel is stale when that exceeds ``timeout_s``.
    """

    channel: str
    received: bool
    age_s: float
    timeout_s: float

    @property
    def stale(self) -> bool:
        return self.age_s > self.timeout_s

    def reason(self) -> str:
        what = "no message yet" if not self.received else "no message"
        return f"{self.channel}: {what} for {self.age_s:.3f} s (timeout {self.timeout_s:g} s)"


@dc.dataclass(frozen=True)
class HardwareStatus:
    """Every status channel of a hardware-mode station (the ``hardware_status`` port)."""

    channels: tuple[ChannelStatus, ...] = ()

    @property
    def stale(self) -> bool:
        """Some channel has been silent for longer than its timeout: stop and hold."""
        return any(c.stale for c in self.channels)

    @property
    def ok(self) -> bool:
        """Every channel has delivered a message and none is stale."""
        return all(c.received and not c.stale for c in self.channels)

    @property
    def stale_channels(self) -> tuple[str, ...]:
        return tuple(c.channel for c in self.channels if c.stale)

    def channel(self, name: str) -> ChannelStatus:
        for c in self.channels:
            if c.channel == name:
                return c
        raise KeyError(f"no status channel '{name}' (has: "
                       f"{', '.join(c.channel for c in self.channels)})")

    def reason(self) -> str:
        """One line naming the stale channels ('' when none is)."""
        return "; ".join(c.reason() for c in self.channels if c.stale)


class HardwareStatusAggregator(LeafSystem):
    """Collects the ``ChannelStatus`` of every receiver into one ``HardwareStatus``.

    .. pydrake_system::

        name: HardwareStatusAggregator
        input_ports:
        - <channel> (one per channel)
        output_ports:
        - hardware_status
    """

    def __init__(self, channels: list[str]):
        super().__init__()
        self._inputs = [
            self.DeclareAbstractInputPort(name, AbstractValue.Make(ChannelStatus(name, False, 0.0,
                                                                                 0.0)))
            for name in channels
        ]
        self.DeclareAbstractOutputPort(
            "hardware_status", lambda: AbstractValue.Make(HardwareStatus()), self._calc,
            prerequisites_of_calc={self.all_input_ports_ticket()},
        )

    def _calc(self, context, output) -> None:
        output.set_value(HardwareStatus(tuple(port.Eval(context) for port in self._inputs)))
