# One segment of a manipulation plan. Times in `trajectory.points[].time_from_start` count from
# the segment's own start; `t_offset` is the segment start relative to ManipulationPlan.start_time.

string APPROACH = "approach"            # start state -> above the moving grasp
string TRACKING = "tracking"            # descend, track the belt, grasp
string RETREAT = "retreat"              # lift off the belt
string PRE_PLACE = "pre_place"          # transfer to above the bin
string PLACE_APPROACH = "place_approach"
string PLACE_RETREAT = "place_retreat"

string name                             # one of the names above
builtin_interfaces/Duration t_offset    # segment start after plan start
trajectory_msgs/JointTrajectory trajectory  # header.stamp: the segment's absolute start time
GripperCommand gripper_command_at_end   # command issued when the segment ends (ACTION_NONE: none)
