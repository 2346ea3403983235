#pragma once
// Image files through OpenCV's codecs, with quadtrack's error contract: an
// unreadable or empty image is an io::InputError naming the file, and images
// are written whole or not at all (io::writeFileAtomic).

#include <opencv2/core/mat.hpp>
#include <string>

namespace quadtrack::vision {

/// 8-bit BGR (grey images are expanded, alpha is dropped).
cv::Mat readColorImage(const std::string& path);
/// 8-bit grey.
cv::Mat readGrayImage(const std::string& path);

/// Encodes by the file's extension (.png, .jpg, ...; InputError for one
/// OpenCV cannot write) and writes atomically.
void writeImage(const std::string& path, const cv::Mat& image);

}  // namespace quadtrack::vision
