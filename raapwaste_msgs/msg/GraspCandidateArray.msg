# Grasp candidates produced from one detection update.
std_msgs/Header header
GraspCandidate[] candidates
