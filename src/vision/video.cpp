#include "quadtrack/vision/video.hpp"

#include <cstdio>
#include <opencv2/videoio.hpp>

namespace quadtrack::vision {

Mp4Writer::Mp4Writer(std::string path, double fps, cv::Size size)
    : path_(std::move(path)),
      partial_(path_ + ".partial.mp4"),
      writer_(std::make_unique<cv::VideoWriter>()) {
  writer_->open(partial_, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, size);
  if (!writer_->isOpened()) error_ = "OpenCV's VideoWriter cannot open " + partial_ + " (mp4v)";
}

Mp4Writer::~Mp4Writer() {
  if (finished_) return;
  writer_->release();
  std::remove(partial_.c_str());
}

void Mp4Writer::write(const cv::Mat& bgr) {
  if (error_.empty()) writer_->write(bgr);
}

std::string Mp4Writer::finish() {
  if (!error_.empty()) return error_;
  writer_->release();
  finished_ = true;
  if (std::rename(partial_.c_str(), path_.c_str()) != 0) {
    std::remove(partial_.c_str());
    return "cannot rename " + partial_ + " to " + path_;
  }
  return "";
}

}  // namespace quadtrack::vision
