# One command for any gripper, through one interface.
# Finger gripper: `opening_m` is the opening setpoint (m). Vacuum: `pressure_pa` is the target
# pressure relative to ambient (Pa, negative = suction; 0 = release/blow-off).

uint8 ACTION_NONE = 0     # leave the gripper as it is
uint8 ACTION_GRASP = 1    # close the fingers to opening_m / build up suction to pressure_pa
uint8 ACTION_RELEASE = 2  # open the fingers to opening_m / vent to ambient
uint8 ACTION_PREPARE = 3  # pre-shape: open the fingers to opening_m before a grasp

uint8 action
float64 opening_m         # finger opening setpoint, m
float64 pressure_pa       # vacuum target pressure relative to ambient, Pa
float64 max_effort_n      # finger force limit, N (0 = gripper default)
