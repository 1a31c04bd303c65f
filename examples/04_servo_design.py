"""Pfeffer, Khatib & Hake 1989: eq (22) from Table II by ZOH at T = 2 ms, coefficient by coefficient."""
from torque_servo import design

print(design.format_eq22_table(design.reproduce_eq22()))
