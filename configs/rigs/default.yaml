name: default
description: Overhead camera 2 m above a 2 m x 1.5 m arena; red front marker, green rear marker, blue goal.
camera:
  source: "0"                 # a device index, a video file, an image folder or an http/rtsp URL
  max_frame_age_s: 0.1        # a newer frame than this is required; older ones are refused
  open_timeout_s: 5.0         # a source that gives no frame in this time is an error
  read_timeout_s: 2.0         # a source that stops delivering for this long is an error
markers:                      # OpenCV HSV: hue 0-179, saturation and value 0-255
  front:                      # red wraps around hue 0: two ranges either side of it
    hsv: [{h: [0, 10], s: [110, 255], v: [60, 255]}, {h: [165, 179], s: [110, 255], v: [60, 255]}]
    height_m: null            # null: the height the calibration was made for
  rear:
    hsv: [{h: [40, 85], s: [90, 255], v: [50, 255]}]
    height_m: null
  goal:                       # remove to always use the course's configured goal
    hsv: [{h: [95, 130], s: [110, 255], v: [50, 255]}]
    height_m: 0.0
detection:
  min_area_px: 25             # smaller blobs count as not seen
  min_roundness: 0.6          # minor/major axis ratio of the blob; 1 is a circle
  search_window_px: 40        # half-size of the window searched around the last position
  downscale: null             # full-frame search on a frame this many times smaller (null: ~320 px wide)
  opening_px: 3               # morphological opening that removes specks
arena:
  x_m: [-0.5, 1.5]
  y_m: [-0.75, 0.75]
calibration:
  max_rms_px: 1.0             # held-out reprojection error above which a calibration is refused
  max_floor_error_mm: 3.0     # held-out mean floor error above which it is refused
