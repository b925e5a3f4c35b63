# Tolerance for one joint, as control_msgs/JointTolerance: 0 = use the controller's default,
# -1 = no limit. Units: rad or m and their time derivatives.
string name
float64 position
float64 velocity
float64 acceleration
