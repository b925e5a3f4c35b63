# All objects newly reported by one perception update.
std_msgs/Header header          # stamp = time of the camera frame; frame_id = "conveyor"
DetectedObject[] objects
