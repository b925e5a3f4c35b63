# raapwaste-perception: camera model, segmentation, tracking and classification.
# Units SI (m, s, rad) unless the name says px. Every name is declared (with its range) in
# raapwaste_perception.config.PERCEPTION_PARAMS; the defaults there describe the sim's camera.
raapwaste_perception:
  ros__parameters:
    # camera looking straight down at the belt; intrinsics from CameraInfo when it arrives
    # (camera.use_camera_info), else from fx..cy, else from the field of view (fx = fy,
    # principal point at the centre)
    camera.width_px: 640
    camera.height_px: 480
    camera.hfov_rad: 0.9036       # the sim's 40 deg vertical FOV at 640x480
    camera.fx: 0.0                # 0 = derive from hfov_rad
    camera.fy: 0.0
    camera.cx: 0.0
    camera.cy: 0.0
    camera.use_camera_info: true
    camera.depth: true            # the pieces' heights from /camera/depth/image_raw (REP 118)
    # best effort matches every camera publisher (the sim's is best effort); raapwaste replay
    # offers reliable, so true there (in a later parameter file) gets every frame after a stall
    camera.reliable: false
    camera.queue_depth: 30        # frames held while busy (10 s at the sim's 3 Hz)
    camera.x_m: -1.2              # optical centre in the conveyor frame (raapwaste_sim camera)
    camera.y_m: 0.0
    camera.z_m: 1.0
    camera.yaw_rad: -1.5707963267948966  # image top = downstream (+x), image right = -y
    projection_plane_z_m: 0.012   # mean centre height of the sim's pieces: removes parallax
    belt.width_m: 0.6             # pixels beside the belt (the floor) are never objects
    segmentation.diff_threshold: 25.0    # sim: keeps shaded rims (see bench, sim_sequence)
    segmentation.dark_threshold: 0.0     # 12.0 finds dark rubber on the real belt (see bench)
    segmentation.blur_px: 5
    segmentation.open_px: 5
    segmentation.close_px: 7
    segmentation.min_area_px: 150
    segmentation.max_area_fraction: 0.5
    segmentation.split_touching: true
    segmentation.split_ratio: 1.3
    segmentation.min_peak_px: 6.0
    segmentation.border_margin_px: 2
    tracking.speed_mps: 0.35
    tracking.gate_m: 0.04
    tracking.max_missed_frames: 3
    tracking.exit_x_m: 10.0
    # default (= sim): raapwaste_perception/data/material_classifier_sim.joblib, trained on the
    # sim's camera; cdw: the model trained on real CDW images (concrete/brick/wood/rubber)
    classifier.model_path: default
    classifier.min_confidence: 0.6       # below: 'unknown', the piece is left on the belt
    # the classifier's labels -> the cell's sorting classes (stone, wood, plastic): the sim's
    # own materials, and the real classes of the cdw model
    classifier.label_map: [stone=stone, wood=wood, plastic=plastic, concrete=stone,
                           brick=stone, rubber=plastic]
    diagnostics_period_s: 1.0
