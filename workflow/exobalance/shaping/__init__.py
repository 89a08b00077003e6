"""Energy shaping (paper 002, Lv, Zhu and Gregg 2018): the actuator designs, the 8-DOF biped, the
shaping control laws, walking simulation, periodic gaits and their tables, PE shaping of the
knee-ankle exoskeleton."""
