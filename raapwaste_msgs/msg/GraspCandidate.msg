# A grasp for one detected object, valid at `header.stamp`; at a later time t the grasp is this
# pose translated by conveyor_velocity * (t - header.stamp).
# Frame: header.frame_id is the conveyor frame. Units: m, s, rad.

uint8 GRIPPER_VACUUM = 0
uint8 GRIPPER_FINGER = 1

std_msgs/Header header          # stamp = the time the pose holds for
uint64 object_id                # DetectedObject.id this grasp is for
string material                 # "stone", "wood", "plastic" or "unknown"
uint8 gripper_type              # GRIPPER_VACUUM or GRIPPER_FINGER
geometry_msgs/Pose pose         # TCP pose at grasp, conveyor frame; tool z points down
float64 opening_width_m         # finger opening to close from, m (0 for vacuum)
string target_bin               # name of the bin the object belongs in
geometry_msgs/Vector3 conveyor_velocity  # belt velocity, m/s, conveyor frame
