# A complete, time-synchronised pick-and-place plan for one object. It is valid only for the
# time it was made for: the executor refuses it once `start_time` has passed.
# Frame of the poses: conveyor. Units: m, s.

std_msgs/Header header                  # stamp = time the plan was made
uint64 object_id
string material
string target_bin
builtin_interfaces/Time start_time      # the robot must start the first segment at this time
PlanSegment[] segments                  # in execution order
GripperCommand initial_gripper_command  # issued at start_time (e.g. pre-shape the fingers)
builtin_interfaces/Time predicted_pick_time  # time the tool meets the object
geometry_msgs/Pose predicted_pick_pose  # TCP pose at predicted_pick_time, conveyor frame
builtin_interfaces/Duration total_duration
string rule                             # scheduling rule that chose this plan (e.g. "SPT")
uint32 candidates_evaluated             # projected candidates the rule ran through the pipeline
