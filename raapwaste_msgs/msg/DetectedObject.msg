# One physical object seen on the belt, reported once by the tracker with a stable id.
# Frame: header.frame_id is the conveyor frame ("conveyor"): x along belt travel, z up,
# belt top surface at z = 0, y = 0 on the belt centre line. Units: m, s.

std_msgs/Header header          # stamp = detection time (the time the pose below holds for)
uint64 id                       # stable object id, unique within a run
string material                 # material class: "stone", "wood", "plastic" or "unknown"
float32 confidence              # classifier confidence of `material`, 0..1
geometry_msgs/Polygon contour   # object outline on the belt plane, m, conveyor frame (z = 0)
geometry_msgs/Point centroid    # centroid of the outline, m, conveyor frame
float64 height_m                # estimated object height above the belt, m (0 if unknown)
geometry_msgs/Vector3 conveyor_velocity  # belt velocity at detection time, m/s, conveyor frame
