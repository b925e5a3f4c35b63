# Record the small CDW stream the project ships (data/cdw_stream): the simulator renders the
# camera, perception detects, the recorder writes camera, detections, sim events and /clock, and
# ends the launch once the bag spans duration_s of sim time. No robot is driven (it stays idle),
# so every object rides the belt past the camera and the cell. One command does it all, and
# then checks the bag is whole (no frame lost) and describes it (see data/README.md):
#   .venv/bin/python -m raapwaste_launch.cdw_stream data/cdw_stream --duration-s 20
# It runs this description with
#   FASTRTPS_DEFAULT_PROFILES_FILE=raapwaste_bags/fastdds_large_frames.xml
# (with Fast DDS's defaults a 640x480 frame does not fit shared memory and best-effort frames
# are lost). By hand: export that variable, then
#   ./raapwaste launch config/launch/record_stream.yaml --set output=data/cdw_stream
name: record_stream
settings:
  output: data/cdw_stream        # bag folder to create (must not exist)
  duration_s: 20.0               # span of the bag, sim seconds
  seed: 7                        # placement sequence of the sim (fixed: reproducible stream)
  placement_rate_per_min: 30.0   # Poisson arrivals, objects/min: several objects in 20 s
  camera_rate_hz: 3.0            # frames per sim second (light on a loaded machine: no frame lost)
  real_time_factor: 0.5          # sim s per wall s; perception (about 0.2 s a frame) answers every frame

nodes:
  # The recorder first, so it is listening before the sim's first frame.
  - name: recorder
    executable: raapwaste
    args: [record, --no-config]
    params_files: [config/common.yaml, config/record.yaml]
    parameters:
      output: ${output}
      max_duration_s: ${duration_s}
      topics: [/camera/image_raw, /camera/camera_info, /raapwaste/detections,
               /raapwaste/sim/events, /clock]
      status_period_s: 5.0
    ends_launch: true
  - name: raapwaste_perception
    executable: raapwaste-perception
    params_files: [config/common.yaml, config/perception.yaml]
  - name: raapwaste_sim
    executable: raapwaste-sim
    params_files: [config/common.yaml, config/sim.yaml]
    parameters:
      seed: ${seed}
      placement_rate_per_min: ${placement_rate_per_min}
      real_time_factor: ${real_time_factor}
      detector: perception
      camera.enabled: true
      camera.rate_hz: ${camera_rate_hz}
