# What one robot of a line announces on /raapwaste/line/claims
# (raapwaste_line.claims.Announcement): every piece it claims, sent at every change and
# periodically (it is the robot's heartbeat: a robot not heard for claim_lapse_s lapses with
# its claims), and the last announcement it heard from each peer (their acknowledgement: a
# claim is confirmed once every live peer has acknowledged an announcement that carried it).

builtin_interfaces/Time stamp             # when it was sent (sim time)
uint32 robot_id                           # the announcing robot, 1 = upstream
uint64 sequence                           # counts up from 1 per start of the robot
PieceClaim[] claims                       # every claim it holds
uint32[] heard_robot_ids                  # the peers it hears ...
uint64[] heard_sequences                  # ... and the last sequence heard from each
