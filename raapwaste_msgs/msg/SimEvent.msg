# Ground truth from the simulator about one object: never from a planner's own word.
uint8 SPAWNED = 0         # placed on the belt
uint8 GRASPED = 1         # attached to the gripper
uint8 PLACED = 2          # came to rest inside bin `bin`
uint8 DROPPED = 3         # released or fell somewhere that is not a bin
uint8 LEFT_BELT = 4       # carried off the downstream end of the belt
uint8 MISSED = 5          # an approach closed the gripper but nothing attached
uint8 RELEASED = 6        # let go by the gripper on command (PLACED or DROPPED follows)

std_msgs/Header header    # stamp = sim time of the event
uint8 event
uint64 object_id
string material
string bin                # bin name for PLACED, else empty
geometry_msgs/Pose pose   # object pose at the event, conveyor frame
uint8 robot               # the robot of a line whose gripper made the event (0 = the first)
