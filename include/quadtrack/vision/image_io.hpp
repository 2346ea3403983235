#pragma once
// Image files through OpenCV's codecs, with quadtrack's error contract: an
// unreadable or empty image is an io::InputError naming the file, and images
// are written whole or not at all (io::writeFileAtomic).
//
// An image is read as bytes (io::readInputFile: a regular file of at most
// 64 MiB), its size is read from its header (PNG, JPEG, BMP, TIFF, PNM; no
// other format is decoded) and bounded before anything is decoded, and the
// codecs' own messages (libpng's "Read Error", libjpeg's "Premature end of
// JPEG file") are kept off stderr while decoding, so that a bad image gives
// the one line of its InputError.

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <string>

#include "quadtrack/vision/camera.hpp"

namespace quadtrack::vision {

/// The most pixels an image or a camera may have (25 megapixels: 6000 x 4000
/// and more; decoding 20000 x 20000 took 10 s and 2 GB).
constexpr std::int64_t kMaxImagePixels = kMaxCameraPixels;

/// The largest |pixel coordinate| of a correspondence (--points).
constexpr double kMaxPixelCoordinate_px = 1e6;

/// What an image file's header says, before decoding.
struct ImageHeader {
  std::string format;           // "PNG", "JPEG", "BMP", "TIFF", "PNM"
  std::int64_t width_px = 0;
  std::int64_t height_px = 0;
  bool float_samples = false;  // TIFF SampleFormat 3 (IEEE floating point)
};

/// The header of an encoded image, or nothing for a format it does not read
/// (which decodeImage then refuses) or a header cut short.
std::optional<ImageHeader> readImageHeader(const std::string& bytes);

/// Decodes encoded image bytes (`source` names them in errors) as 8-bit BGR
/// (`gray` false) or grey: the path of readColorImage and readGrayImage.
/// Throws io::InputError for an empty, corrupt, too large (kMaxImagePixels)
/// or floating-point image, and for any format readImageHeader does not read.
cv::Mat decodeImage(const std::string& bytes, const std::string& source, bool gray);

/// 8-bit BGR (grey images are expanded, alpha is dropped).
cv::Mat readColorImage(const std::string& path);
/// 8-bit grey.
cv::Mat readGrayImage(const std::string& path);

/// Encodes by the file's extension (.png, .jpg, ...; InputError for one
/// OpenCV cannot write) and writes atomically.
void writeImage(const std::string& path, const cv::Mat& image);

}  // namespace quadtrack::vision
