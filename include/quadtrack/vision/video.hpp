#pragma once
// The one MP4 writer of quadtrack: OpenCV's VideoWriter with the mp4v codec
// (MPEG-4 part 2), writing "<path>.partial.mp4" and renaming it to `path`
// when complete, so that a video that exists is whole. Frames are written as
// they come (no whole-video-in-memory call: a long walk would need gigabytes).

#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace cv {
class VideoWriter;  // opencv_videoio stays inside vision
}

namespace quadtrack::vision {

class Mp4Writer {
 public:
  /// Opens the partial file for frames of `size` (BGR); error() says why not.
  Mp4Writer(std::string path, double fps, cv::Size size);
  /// Removes the partial file of a video not finished.
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  /// Empty while the writer can take frames.
  const std::string& error() const { return error_; }
  void write(const cv::Mat& bgr);
  /// Closes the video and renames it into place; returns "" or why not.
  std::string finish();

 private:
  std::string path_, partial_, error_;
  std::unique_ptr<cv::VideoWriter> writer_;
  bool finished_ = false;
};

}  // namespace quadtrack::vision
