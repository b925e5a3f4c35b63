# The paper's metrics, computed from ground truth (SimEvent) over [0, elapsed].
std_msgs/Header header
float64 elapsed_s
float64 sorting_throughput_per_min   # ST: objects picked and placed per minute
float64 sorting_ratio_pct            # SR: % of detected objects with a complete executed plan
float64 grasping_success_pct         # GS: % of approached objects really grasped
float64 placement_rate_per_min       # PR: objects placed on the belt per minute
MaterialCounts total
MaterialCounts[] per_material
