"""The LCM buses of a hardware-mode station (or of the hardware-sim that stands in for it).

Drake's ``ApplyLcmBusConfig`` hides the ``DrakeLcm`` behind an ``LcmInterfaceSystem``, which
pydrake cannot subscribe a Python handler to; our receivers decode messages in Python (so that
a malformed one is dropped, not fatal), so each bus is opened here as a ``DrakeLcm`` from the
scenario's ``lcm_buses`` and pumped by an ``LcmInterfaceSystem`` built on it.

A bus at ``memq://null`` — the scenario default, which opts a *simulation* out of LCM — is
opened at LCM's default URL ``udpm://239.255.76.67:7667?ttl=0`` (UDP multicast that never
leaves the machine): a hardware station without a bus could never hear its robot.

A UDP multicast URL without LCM's ``recv_buf_size`` option gets ``RECV_BUF_SIZE`` (4 MiB,
capped by the kernel's ``net.core.rmem_max``): a camera's image array is hundreds of
kilobytes in many datagrams, and the kernel's default receive buffer (about 200 kB) drops
some of them whenever the process is busy for a moment, losing whole images.
"""

from __future__ import annotations

from collections.abc import Mapping

from pydrake.lcm import DrakeLcm, DrakeLcmInterface, DrakeLcmParams
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmBuses, LcmInterfaceSystem

DEFAULT_HARDWARE_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
RECV_BUF_SIZE = 4 * 1024 * 1024


def hardware_lcm_url(params: DrakeLcmParams) -> str:
    """The URL a hardware-mode bus opens: the scenario's, or the default for
    ``memq://null``; a ``udpm://`` one with ``recv_buf_size`` (module docstring)."""
    url = params.lcm_url
    if url in ("", LcmBuses.kLcmUrlMemqNull):
        url = DEFAULT_HARDWARE_LCM_URL
    if url.startswith("udpm://") and "recv_buf_size=" not in url:
        url += ("&" if "?" in url else "?") + f"recv_buf_size={RECV_BUF_SIZE}"
    return url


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
