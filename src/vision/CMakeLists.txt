# quadtrack::vision: the ceiling camera (docs/commands/vision.md). Colour recognition, the
# floor homography (Ceres), camera calibration and a synthetic camera (OpenCV).
# The core does not depend on it; the CLI does.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco videoio)
find_package(Ceres 2 REQUIRED)

quadtrack_library(vision SOURCES
  camera.cpp
  palette.cpp
  vision_config.cpp
  image_io.cpp
  circle_fit.cpp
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
# Public headers use cv::Mat (opencv_core) and the io layer; imgproc, codecs,
# calib3d, aruco, videoio and Ceres stay inside.
target_link_libraries(quadtrack_vision
  PUBLIC quadtrack_io opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco opencv_videoio Ceres::ceres)
