"""Every scenario builds in hardware mode with the simulated station's real ports."""

from __future__ import annotations

import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import PortDataType

from diagrams.hardware_sim import make_hardware_sim
from stations.hardware import HARDWARE_ONLY_PORTS, HardwareStatus
from stations.scenario import load_scenario
from stations.station import SIM_ONLY_PORTS, make_station
from tests.conftest import bundled_scenarios


def _signature(port) -> tuple:
    """What a port carries: vector size, or the Python type of its abstract value."""
    if port.get_data_type() == PortDataType.kVectorValued:
        return ("vector", port.size())
    return ("abstract", type(port.Allocate().get_value()).__name__)


def _ports(station, kind: str) -> dict[str, tuple]:
    count = station.num_input_ports() if kind == "in" else station.num_output_ports()
    get = station.get_input_port if kind == "in" else station.get_output_port
    return {get(i).get_name(): _signature(get(i)) for i in range(count)}


def _real(ports: dict[str, tuple]) -> dict[str, tuple]:
    return {name: sig for name, sig in ports.items()
            if name not in SIM_ONLY_PORTS and not name.startswith("cloth.")}


@pytest.mark.parametrize(("path", "name"), bundled_scenarios(),
                         ids=[f"{p.name.split('.')[0]}-{n}" for p, n in bundled_scenarios()])
def test_hardware_station_exports_the_simulated_stations_real_ports(path, name):
    scenario = load_scenario(filename=path, scenario_name=name)
    lcm = DrakeLcm(f"memq://ports_{name}")
    hardware = make_station(scenario, hardware=True, lcm=lcm)
    assert hardware.get_name() == "station"
    # The garments only add simulation-only cloth.* ports and take seconds to settle. The
    # simulated station is the one inside the hardware-sim, which must wire every port too.
    scenario.garments = []
    hardware_sim = make_hardware_sim(scenario, lcm=lcm)
    simulated = hardware_sim.GetSubsystemByName("station")
    assert hardware_sim.num_input_ports() == 0, "the hardware-sim feeds every station input"

    sim_outputs = _ports(simulated, "out")
    hw_outputs = _ports(hardware, "out")
    assert set(SIM_ONLY_PORTS) <= set(sim_outputs)  # the filter below removes something real
    assert _real(sim_outputs)  # and leaves something
    assert {n: s for n, s in hw_outputs.items() if n not in HARDWARE_ONLY_PORTS} == \
        _real(sim_outputs)
    assert _ports(hardware, "in") == _ports(simulated, "in")
    for port in HARDWARE_ONLY_PORTS:
        assert isinstance(hardware.GetOutputPort(port).Allocate().get_value(), HardwareStatus)
    assert not any(hardware.HasOutputPort(p) for p in SIM_ONLY_PORTS)


def test_a_driver_on_an_unknown_bus_is_named():
    scenario = load_scenario(filename=bundled_scenarios()[0][0], scenario_name="default")
    driver = next(iter(scenario.model_drivers.values()))
    driver.lcm_bus = "robot_bus"
    with pytest.raises(ValueError, match=r"model_drivers\.\w+: lcm_bus 'robot_bus'"):
        make_station(scenario, hardware=True)


def test_lcm_is_only_for_hardware_mode():
    scenario = load_scenario(filename=bundled_scenarios()[0][0], scenario_name="default")
    with pytest.raises(ValueError, match="hardware=True only"):
        make_station(scenario, lcm=DrakeLcm("memq://x"))
