#include "quadtrack/vision/image_io.hpp"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <system_error>
#include <vector>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::vision {

namespace {

cv::Mat readImage(const std::string& path, int flags) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw io::InputError(path, "cannot read image: no such file");
  }
  if (std::filesystem::file_size(path, ec) == 0) {
    throw io::InputError(path, "cannot read image: the file is empty");
  }
  cv::Mat image;
  try {
    image = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw io::InputError(path, "cannot decode image: " + e.msg);
  }
  if (image.empty()) {
    throw io::InputError(path, "cannot decode image: not an image format OpenCV reads, or corrupt");
  }
  return image;
}

}  // namespace

cv::Mat readColorImage(const std::string& path) { return readImage(path, cv::IMREAD_COLOR); }

cv::Mat readGrayImage(const std::string& path) { return readImage(path, cv::IMREAD_GRAYSCALE); }

void writeImage(const std::string& path, const cv::Mat& image) {
  const std::string ext = std::filesystem::path(path).extension().string();
  std::vector<unsigned char> bytes;
  bool ok = false;
  try {
    ok = !ext.empty() && cv::haveImageWriter(path) && cv::imencode(ext, image, bytes);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) {
    throw io::InputError(path,
                         "cannot write image: expected a file name ending in an image "
                         "format OpenCV writes (.png, .jpg, .bmp, ...), found '" +
                             ext + "'");
  }
  io::writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace quadtrack::vision
