# One robot's claim on one piece, in a line of robots along one belt
# (raapwaste_line.claims.Claim). Of two claims on one piece, a committed one wins, then the
# earlier predicted pick, then the lower robot id.

uint32 robot_id                           # the claiming robot's place in the line, 1 = upstream
uint64 object_id                          # the piece (DetectedObject.id)
builtin_interfaces/Time predicted_pick    # when the robot predicts to grasp it (sim time)
builtin_interfaces/Time claimed           # when it first claimed it
bool committed                            # its plan is about to start: no later claim takes it
