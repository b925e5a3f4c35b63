# raapwaste-perception: camera model, segmentation, tracking and classification.
# Units SI (m, s, rad) unless the name says px.
raapwaste_perception:
  ros__parameters:
    # camera looking straight down at the belt; intrinsics from CameraInfo when it arrives,
    # else from the field of view and resolution below (fx = fy, principal point at centre)
    camera.width_px: 640
    camera.height_px: 480
    camera.hfov_rad: 0.9
    camera.fx: 0.0            # 0 = derive from hfov_rad
    camera.fy: 0.0
    camera.cx: 0.0
    camera.cy: 0.0
    camera.x_m: 0.0           # optical centre in the conveyor frame
    camera.y_m: 0.0
    camera.z_m: 0.9
    camera.yaw_rad: 0.0       # 0: image u along +x (travel), image v along -y
    projection_plane_z_m: 0.0
    segmentation.diff_threshold: 40.0
    segmentation.dark_threshold: 0.0     # 12.0 finds dark rubber on the real belt (see bench)
    segmentation.blur_px: 5
    segmentation.open_px: 5
    segmentation.close_px: 7
    segmentation.min_area_px: 150
    segmentation.max_area_fraction: 0.5
    segmentation.split_touching: true
    segmentation.peak_ratio: 0.7
    segmentation.min_peak_px: 6.0
    segmentation.border_margin_px: 2
    segmentation.background_history: 15  # frames in the running-median belt model
    tracking.speed_mps: 0.35
    tracking.gate_m: 0.04
    tracking.max_missed_frames: 3
    tracking.exit_x_m: 10.0
    classifier.model_path: ''            # .npz from raapwaste_perception.classification
    classifier.min_confidence: 0.6
