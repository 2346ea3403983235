# quadtrack::vision: the ceiling camera. Colour recognition, the floor
# homography (Ceres), camera calibration and a synthetic camera (OpenCV). Its
# layers and packages are in cmake/layers.json; the core does not depend on it.

quadtrack_library(vision SOURCES
  camera.cpp
  camera_window.cpp
  palette.cpp
  vision_config.cpp
  image_io.cpp
  circle_fit.cpp
  blobs.cpp
  hsv.cpp
  classify.cpp
  foreground.cpp
  detect.cpp
  robot_pose.cpp
  homography.cpp
  calibration.cpp
  render.cpp
  overlay.cpp
  vision_json.cpp
  image_run.cpp
  walk_animation.cpp
  video.cpp
  summary.cpp)
# The fits' square roots take sums of squares and no floating-point trap is
# enabled: without errno and trapping math their loops vectorise (the same numbers).
set_source_files_properties(circle_fit.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
# Public headers use cv::Mat (opencv_core); imgproc, codecs, calib3d, aruco,
# videoio and Ceres stay inside.
target_link_libraries(quadtrack_vision
  PUBLIC opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco opencv_videoio Ceres::ceres)
