"""RaapWaste perception: camera images of the belt in, tracked detections and grasps out.

Pure-Python library (no rclpy): segmentation (:mod:`.segmentation`), material classification
(:mod:`.classification`), the camera model (:mod:`.projection`), belt tracking
(:mod:`.tracking`), the grasp pose generator (:mod:`.grasp`, the paper's Algorithm 1 for two
fingers) and the per-frame pipeline that strings them together (:mod:`.pipeline`). ROS nodes are
thin adapters on top of these modules.
"""
