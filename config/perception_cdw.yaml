# raapwaste-perception on a real CDW line like the cdw_stacked images (a dark rubber belt seen
# from above at about 1 mm per pixel, 1024 x 960 px): pass it after config/perception.yaml,
# with the camera's own intrinsics and pose. bench/bench_perception.py scores these values.
raapwaste_perception:
  ros__parameters:
    camera.width_px: 1024
    camera.height_px: 960
    segmentation.work_scale: 0.5          # segment at 2 mm/px: ~4x faster, masks scaled back
    segmentation.normalise: true          # belt -> fixed grey: thresholds hold under any light
    segmentation.diff_threshold: 40.0     # bright and coloured pieces (brick, concrete, wood)
    segmentation.dark_threshold: 12.0     # dark pieces: 12 grey levels below the belt
    # rubber shows 2-5x the belt's relative local contrast: rubber IoU 0.73 on cdw_stacked
    # (bench_perception)
    segmentation.texture_threshold: 2.0
    segmentation.texture_window_px: 5
    segmentation.texture_blur_px: 9
    segmentation.texture_max_rise: 3.0    # a lighter patch of belt, a bright piece's edge: no piece
    segmentation.dark_close_px: 21        # 42 mm: rubber's texture is patchy, its outline is not
    segmentation.belt_step: 2             # the belt's streaks and light falloff, followed over frames
    segmentation.min_area_px: 300         # 1200 mm^2 at 2 mm/px: a piece under ~35 mm is a fine
    segmentation.split_touching: true
    segmentation.split_ratio: 1.3
    segmentation.min_peak_px: 8.0         # pieces of >= 32 mm across are split off
    classifier.model_path: cdw            # concrete / brick / wood / rubber
    classifier.min_confidence: 0.6
