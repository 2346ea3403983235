#include "quadtrack/vision/image_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "quadtrack/io/files.hpp"
#include "quadtrack/io/input_error.hpp"

namespace quadtrack::vision {

namespace {

std::uint32_t be16(const std::string& b, std::size_t i) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[i])) << 8) |
         static_cast<unsigned char>(b[i + 1]);
}
std::uint32_t be32(const std::string& b, std::size_t i) { return (be16(b, i) << 16) | be16(b, i + 2); }
std::uint32_t le16(const std::string& b, std::size_t i) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[i + 1])) << 8) |
         static_cast<unsigned char>(b[i]);
}
std::uint32_t le32(const std::string& b, std::size_t i) { return (le16(b, i + 2) << 16) | le16(b, i); }

std::optional<ImageHeader> pngHeader(const std::string& b) {
  if (b.size() < 24 || b.compare(12, 4, "IHDR") != 0) return std::nullopt;
  return ImageHeader{"PNG", be32(b, 16), be32(b, 20), false};
}

std::optional<ImageHeader> jpegHeader(const std::string& b) {
  if (b.size() < 4) return std::nullopt;
  std::size_t i = 2;
  while (i + 9 < b.size()) {
    if (static_cast<unsigned char>(b[i]) != 0xFF) return std::nullopt;
    const unsigned marker = static_cast<unsigned char>(b[i + 1]);
    if (marker == 0xFF) {  // fill byte
      ++i;
      continue;
    }
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                     marker != 0xCC;
    if (sof) return ImageHeader{"JPEG", be16(b, i + 7), be16(b, i + 5), false};
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // no frame before the scan
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
      i += 2;
      continue;
    }
    i += 2 + be16(b, i + 2);
  }
  return std::nullopt;
}

std::optional<ImageHeader> bmpHeader(const std::string& b) {
  if (b.size() < 26) return std::nullopt;
  const std::int64_t w = static_cast<std::int32_t>(le32(b, 18));
  const std::int64_t h = static_cast<std::int32_t>(le32(b, 22));
  return ImageHeader{"BMP", w < 0 ? -w : w, h < 0 ? -h : h, false};
}

std::optional<ImageHeader> tiffHeader(const std::string& b) {
  if (b.size() < 8) return std::nullopt;
  const bool little = b[0] == 'I';  // "II*\0"; "MM\0*" is big-endian
  const auto u16 = [&](std::size_t i) { return little ? le16(b, i) : be16(b, i); };
  const auto u32 = [&](std::size_t i) { return little ? le32(b, i) : be32(b, i); };
  const std::size_t ifd = u32(4);
  if (ifd + 2 > b.size()) return std::nullopt;
  const std::size_t count = u16(ifd);
  ImageHeader h{"TIFF", 0, 0, false};
  for (std::size_t k = 0; k < count && ifd + 2 + 12 * (k + 1) <= b.size(); ++k) {
    const std::size_t e = ifd + 2 + 12 * k;
    const std::uint32_t tag = u16(e), type = u16(e + 2), n = u32(e + 4);
    std::uint32_t value = type == 3 ? u16(e + 8) : u32(e + 8);
    if (tag == 339 && type == 3 && n > 2) {  // one SampleFormat per sample, elsewhere
      const std::size_t at = u32(e + 8);
      value = at + 2 <= b.size() ? u16(at) : 0;
    }
    if (tag == 256) h.width_px = value;
    if (tag == 257) h.height_px = value;
    if (tag == 339) h.float_samples = value == 3;
  }
  if (h.width_px == 0 || h.height_px == 0) return std::nullopt;
  return h;
}

std::optional<ImageHeader> pnmHeader(const std::string& b) {
  if (b.size() < 3) return std::nullopt;
  std::int64_t dims[2] = {0, 0};
  std::size_t i = 2;
  for (std::int64_t& d : dims) {
    for (;;) {  // whitespace and comments
      while (i < b.size() && std::isspace(static_cast<unsigned char>(b[i]))) ++i;
      if (i < b.size() && b[i] == '#') {
        while (i < b.size() && b[i] != '\n') ++i;
        continue;
      }
      break;
    }
    if (i >= b.size() || !std::isdigit(static_cast<unsigned char>(b[i]))) return std::nullopt;
    while (i < b.size() && std::isdigit(static_cast<unsigned char>(b[i])) && d < (1LL << 40))
      d = d * 10 + (b[i++] - '0');
  }
  return ImageHeader{"PNM", dims[0], dims[1], false};
}

// The formats whose header is read, each by its signature (magic bytes); the
// signatures exclude each other, and each parser reads a file that has its own.
struct HeaderFormat {
  const char* name;
  bool (*has_signature)(const std::string&);
  std::optional<ImageHeader> (*header)(const std::string&);
};

bool hasByteAt(const std::string& b, std::size_t i, unsigned char c) {
  return b.size() > i && static_cast<unsigned char>(b[i]) == c;
}

const HeaderFormat kHeaderFormats[] = {
    {"PNG", [](const std::string& b) { return b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0; },
     pngHeader},
    {"JPEG", [](const std::string& b) { return hasByteAt(b, 0, 0xFF) && hasByteAt(b, 1, 0xD8); },
     jpegHeader},
    {"BMP", [](const std::string& b) { return b.compare(0, 2, "BM") == 0; }, bmpHeader},
    {"TIFF",
     [](const std::string& b) {
       return b.compare(0, 4, std::string("II*\0", 4)) == 0 ||
              b.compare(0, 4, std::string("MM\0*", 4)) == 0;
     },
     tiffHeader},
    {"PNM",
     [](const std::string& b) {
       return b.size() >= 2 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6';
     },
     pnmHeader},
};

// The format whose signature the file starts with, whether or not its header
// can be read.
const HeaderFormat* signatureFormat(const std::string& b) {
  for (const HeaderFormat& f : kHeaderFormats)
    if (f.has_signature(b)) return &f;
  return nullptr;
}

// The codecs print their warnings and errors (libpng, libjpeg, OpenCV's
// "imread_: can't read header") on stderr themselves; while one decodes,
// stderr goes to /dev/null. One decode at a time: fd 2 is the process's.
class QuietStderr {
 public:
  QuietStderr() : lock_(mutex()) {
    std::fflush(stderr);
    std::cerr.flush();
    saved_ = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    std::cerr.flush();
    if (saved_ >= 0) {
      ::dup2(saved_, STDERR_FILENO);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  int saved_ = -1;
};

cv::Mat readImage(const std::string& path, bool gray) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw io::InputError(path, "cannot read image: no such file");
  return decodeImage(io::readInputFile(path, "an image file"), path, gray);
}

}  // namespace

std::optional<ImageHeader> readImageHeader(const std::string& bytes) {
  const HeaderFormat* format = signatureFormat(bytes);
  return format != nullptr ? format->header(bytes) : std::nullopt;
}

cv::Mat decodeImage(const std::string& bytes, const std::string& source, bool gray) {
  if (bytes.empty()) throw io::InputError(source, "cannot read image: the file is empty");
  // Only the formats whose header is read and bounded here reach a decoder.
  // OpenCV's own pixel limit (OPENCV_IO_MAX_IMAGE_PIXELS, 2^30 by default) is
  // read once when the library loads, so it cannot be lowered from here; the
  // other formats OpenCV 4.6 links (WebP, JPEG 2000, Radiance HDR, Sun raster,
  // PFM, PAM) went into their decoders at any size up to 2^30 pixels, and so
  // did a JPEG whose frame header the walk above did not reach
  // (docs/formats.md, "Limits").
  const std::optional<ImageHeader> h = readImageHeader(bytes);
  if (!h) {
    if (const HeaderFormat* format = signatureFormat(bytes))
      throw io::InputError(source, std::string("cannot decode image: a corrupt or truncated ") +
                                       format->name + " file (its header gives no image size)");
    throw io::InputError(source,
                         "cannot decode image: expected a PNG, JPEG, BMP, TIFF or PNM (PBM, PGM, "
                         "PPM) file, found none of their signatures");
  }
  if (h->width_px < 1 || h->height_px < 1 || h->width_px > kMaxImagePixels ||
      h->height_px > kMaxImagePixels || h->width_px * h->height_px > kMaxImagePixels)
    throw io::InputError(source, "expected an image of at most 25 megapixels, found a " +
                                     h->format + " of " + std::to_string(h->width_px) + "x" +
                                     std::to_string(h->height_px) + " pixels");
  if (h->float_samples)
    throw io::InputError(source, "expected an image of 8- or 16-bit samples, found a TIFF of "
                                 "floating-point samples (save it as PNG)");
  cv::Mat image;
  {
    QuietStderr quiet;
    try {
      const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U,
                        const_cast<char*>(bytes.data()));
      image = cv::imdecode(raw, gray ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
    } catch (const std::exception&) {  // cv::Exception, and std::bad_alloc from a codec
      image.release();
    }
  }
  if (image.empty()) {
    throw io::InputError(source,
                         "cannot decode image: a corrupt or truncated " + h->format + " file");
  }
  return image;
}

cv::Mat readColorImage(const std::string& path) { return readImage(path, false); }

cv::Mat readGrayImage(const std::string& path) { return readImage(path, true); }

void writeImage(const std::string& path, const cv::Mat& image) {
  const std::string ext = std::filesystem::path(path).extension().string();
  // The formats decodeImage reads back, so that what quadtrack writes it reads.
  static const char* const kReadable[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif",
                                          ".tiff", ".pbm", ".pgm", ".ppm", ".pnm"};
  std::string lower = ext;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool readable = std::find(std::begin(kReadable), std::end(kReadable), lower) !=
                        std::end(kReadable);
  std::vector<unsigned char> bytes;
  bool ok = false;
  try {
    ok = readable && cv::haveImageWriter(path) && cv::imencode(ext, image, bytes);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) {
    throw io::InputError(path,
                         "cannot write image: expected a file name ending in .png, .jpg, "
                         ".jpeg, .bmp, .tif, .tiff, .pbm, .pgm, .ppm or .pnm, found '" +
                             ext + "'");
  }
  io::writeFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace quadtrack::vision
