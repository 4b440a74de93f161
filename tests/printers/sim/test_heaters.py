"""Simulated heaters: targets held to the machine's maximum, as Marlin limits them."""

from __future__ import annotations

import math

import pytest

from printers.sim.faults import FaultInjector, FaultSpec
from printers.sim.firmware import Firmware, FirmwareSettings
from printers.sim.machine import Heater, MachineSettings


@pytest.mark.parametrize(("asked", "held"), [(210.0, 210.0), (1e5, 285.0), (-5.0, 0.0),
                                             (math.inf, 0.0), (math.nan, 0.0)])
def test_a_target_is_held_to_the_heater_range(asked, held):
    heater = Heater(3.0, MachineSettings(), 285.0)
    heater.set_target(0.0, asked)
    assert heater.target == held
    assert math.isfinite(heater.time_to_target())


def test_waiting_for_an_impossible_temperature_ends():
    """M109 S100000 heats to the maximum and answers, instead of waiting for ever."""
    machine = MachineSettings(time_scale=100.0)
    fw = Firmware(FirmwareSettings(machine=machine, reset_on_connect=False),
                  FaultInjector(FaultSpec()), lambda _: None, 0.0)
    fw.outbox.clear()
    fw.receive(b"M109 S100000\n", 0.0)
    now = 0.0
    for _ in range(10_000):
        fw.advance(now)
        if any(line.startswith("ok") for line in fw.outbox):
            break
        nxt = fw.next_event(now)
        now = nxt if nxt is not None and nxt > now else now + 0.05
    assert any(line.startswith("ok") for line in fw.outbox), list(fw.outbox)[-3:]
    assert fw.hotend.target == machine.hotend_max
    assert now < 300.0 / machine.hotend_rate / machine.time_scale * 2 + 1
