# raapwaste-grasp-generator: detections in, grasp candidates out.
# The material -> bin map is the cell's: pass config/cells/shared.yaml too (cell.material_bins.*).
raapwaste_grasp_generator:
  ros__parameters:
    # finger | vacuum: a gripper of config/robots/grippers.yaml, the one source of its
    # geometry (the fingers' stroke, pre-shape margin, pads and tip clearance)
    gripper: vacuum
    # Outlines whose longer side is shorter are refused. The sim's smallest pieces (25 mm in
    # their largest dimension, config/sim.yaml) show top outlines down to 19 mm: at 25 mm,
    # 7 % of the detections of a trial were refused, though the cup picks them.
    min_size_m: 0.015
    vacuum_height_m: 0.02        # vacuum TCP above the belt when the piece's height is unknown
    vacuum_press_m: 0.004        # ... and below the piece's top when the detection knows it
    default_bin: bin_reject
    diagnostics_period_s: 1.0
