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
