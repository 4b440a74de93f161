"""A simulated Marlin printer on a real pseudo-terminal: serial link, firmware, planner and heaters, with scriptable faults."""
