# The counts behind the metrics, for one material (or "all").
string material
uint32 spawned
uint32 detected
uint32 planned            # a complete manipulation plan was executed
uint32 approached
uint32 grasped
uint32 placed_correct
uint32 placed_wrong_bin
uint32 missed
uint32 dropped
uint32 left_belt
uint32 fell_off_belt     # reached the floor without ever being grasped (pushed off the belt)
uint32 pushed_into_bin   # reached a bin without ever being grasped (not sorted, whichever bin)
uint32 on_belt_at_end    # still on the belt at elapsed_s
uint32 held_at_end       # in the gripper, or released and not yet landed, at elapsed_s
# Every spawned piece is in exactly one of: placed_correct, placed_wrong_bin, dropped,
# fell_off_belt, pushed_into_bin, left_belt, on_belt_at_end, held_at_end.
