"""The LCM buses of a hardware-mode station (or of the hardware-sim that stands in for it).

Drake's ``ApplyLcmBusConfig`` hides the ``DrakeLcm`` behind an ``LcmInterfaceSystem``, which
pydrake cannot subscribe a Python handler to; our receivers decode messages in Python (so that
a malformed one is dropped, not fatal), so each bus is opened here as a ``DrakeLcm`` from the
scenario's ``lcm_buses`` and pumped by an ``LcmInterfaceSystem`` built on it.

A bus at ``memq://null`` — the scenario default, which opts a *simulation* out of LCM — is
opened at LCM's default URL ``udpm://239.255.76.67:7667?ttl=0`` (UDP multicast that never
leaves the machine): a hardware station without a bus could never hear its robot.
"""

from __future__ import annotations

from collections.abc import Mapping

from pydrake.lcm import DrakeLcm, DrakeLcmInterface, DrakeLcmParams
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmBuses, LcmInterfaceSystem

DEFAULT_HARDWARE_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"


def hardware_lcm_url(params: DrakeLcmParams) -> str:
    """The URL a hardware-mode bus opens: the scenario's, or the default for ``memq://null``."""
    if params.lcm_url in ("", LcmBuses.kLcmUrlMemqNull):
        return DEFAULT_HARDWARE_LCM_URL
    return params.lcm_url


def add_lcm_buses(
    lcm_buses: Mapping[str, DrakeLcmParams],
    builder: DiagramBuilder,
    lcm: DrakeLcmInterface | None = None,
) -> dict[str, DrakeLcmInterface]:
    """Opens every bus of ``lcm_buses`` and adds the ``LcmInterfaceSystem`` that pumps it.

    With ``lcm`` given (in-process tests: one ``DrakeLcm("memq://...")`` shared by a
    hardware-mode station and the hardware-sim), every bus name maps to it instead.
    """
    if lcm is not None:
        builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
        return {name: lcm for name in lcm_buses} | {"default": lcm}
    opened: dict[str, DrakeLcmInterface] = {}
    for name, params in lcm_buses.items():
        bus_params = DrakeLcmParams(
            lcm_url=hardware_lcm_url(params),
            channel_suffix=params.channel_suffix,
            defer_initialization=params.defer_initialization,
        )
        opened[name] = DrakeLcm(bus_params)
        builder.AddNamedSystem(f"lcm_interface_{name}", LcmInterfaceSystem(opened[name]))
    return opened


def find_bus(buses: Mapping[str, DrakeLcmInterface], bus: str, user: str) -> DrakeLcmInterface:
    """The bus named ``bus``; ``user`` (e.g. ``"model_drivers.arm"``) names who asked."""
    if bus not in buses:
        raise ValueError(f"{user}: lcm_bus '{bus}' is not in the scenario's lcm_buses "
                         f"(has: {', '.join(sorted(buses)) or 'none'})")
    return buses[bus]
