# State of the gripper, whatever its kind.
uint8 GRIPPER_VACUUM = 0
uint8 GRIPPER_FINGER = 1

std_msgs/Header header
uint8 gripper_type
float64 opening_m         # current finger opening, m (0 for vacuum)
float64 pressure_pa       # current vacuum pressure relative to ambient, Pa (0 for finger)
bool object_held          # true when an object is attached / sensed between fingers
uint64 held_object_id     # id of the held object when the simulator knows it (0 otherwise)
