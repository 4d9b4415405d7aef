#include "bench/video.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "harness/errors.h"

namespace servobench {
namespace {

void DrawBlob(cv::Mat& image, const Blob& b, const cv::Scalar& colour, bool cross, int label) {
  const cv::Point2d c(b.centroid.x(), b.centroid.y());
  const cv::Point2d axis(20 * std::cos(b.axis_angle), 20 * std::sin(b.axis_angle));
  cv::line(image, c - axis, c + axis, colour, 1, cv::LINE_AA);
  if (cross) {
    cv::drawMarker(image, c, colour, cv::MARKER_CROSS, 9, 1);
  } else {
    cv::circle(image, c, 3, colour, 1, cv::LINE_AA);
    cv::putText(image, std::to_string(label), c + cv::Point2d(5, -5), cv::FONT_HERSHEY_SIMPLEX,
                0.35, colour, 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat DrawStereoFrame(const FrameView& frame) {
  cv::Mat out;
  cv::hconcat(*frame.left, *frame.right, out);
  const int width = frame.left->cols;
  for (int c = 0; c < 2; ++c) {
    cv::Mat half = out(cv::Rect(c * width, 0, width, frame.left->rows));
    for (size_t i = 0; i < frame.desired[c]->size(); ++i) {
      DrawBlob(half, (*frame.desired[c])[i], cv::Scalar(60, 60, 255), true, static_cast<int>(i));
    }
    for (size_t i = 0; i < frame.blobs[c]->size(); ++i) {
      DrawBlob(half, (*frame.blobs[c])[i], cv::Scalar(80, 255, 80), false, static_cast<int>(i));
    }
    for (const Eigen::Vector2d& g : frame.goals[c]) {
      cv::drawMarker(half, cv::Point2d(g.x(), g.y()), cv::Scalar(60, 60, 255), cv::MARKER_CROSS, 11, 1);
    }
    for (const Eigen::Vector2d& p : frame.points[c]) {
      cv::circle(half, cv::Point2d(p.x(), p.y()), 4, cv::Scalar(80, 255, 80), 1, cv::LINE_AA);
    }
  }
  cv::putText(out, "k = " + std::to_string(frame.k), cv::Point(4, 12), cv::FONT_HERSHEY_SIMPLEX,
              0.4, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return out;
}

namespace {

void Put32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void Put16(std::string* out, uint16_t v) {
  out->push_back(static_cast<char>(v & 0xff));
  out->push_back(static_cast<char>(v >> 8));
}
void PutFourcc(std::string* out, const char* code) { out->append(code, 4); }

// where the header's counts are, to be filled in by Close()
constexpr uint64_t kRiffSizeAt = 4;
constexpr uint64_t kAvihTotalFramesAt = 12 + 12 + 8 + 16;
constexpr uint64_t kAvihBufferAt = kAvihTotalFramesAt + 12;
constexpr uint64_t kStrhAt = 12 + 12 + 64 + 12;   // its chunk header
constexpr uint64_t kStrhLengthAt = kStrhAt + 8 + 32;
constexpr uint64_t kStrhBufferAt = kStrhLengthAt + 4;
constexpr uint64_t kHeaderBytes = 12 + 12 + 64 + 12 + 64 + 48;   // RIFF, hdrl with avih and strl (strh, strf)
constexpr uint64_t kMoviSizeAt = kHeaderBytes + 4;
constexpr uint64_t kMoviFourccAt = kHeaderBytes + 8;            // idx1's offsets count from here
constexpr uint64_t kMaxAviBytes = uint64_t{1} << 31;             // AVI 1.0's sizes are 32-bit; players want < 2 GiB

}  // namespace

MjpegAviWriter::MjpegAviWriter(const std::string& path, double fps, cv::Size size) : path_(path), size_(size) {
  fd_ = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) Fail("cannot create", errno);
  // the frame rate as a fraction: rate / scale frames a second
  const uint32_t scale = std::abs(fps - std::round(fps)) < 1e-9 ? 1 : 1000;
  const uint32_t rate = static_cast<uint32_t>(std::llround(fps * scale));
  const auto w = static_cast<uint32_t>(size.width), h = static_cast<uint32_t>(size.height);
  std::string header;
  PutFourcc(&header, "RIFF");
  Put32(&header, 0);   // Close()
  PutFourcc(&header, "AVI ");
  PutFourcc(&header, "LIST");
  Put32(&header, 4 + 64 + 12 + 64 + 48);
  PutFourcc(&header, "hdrl");
  PutFourcc(&header, "avih");
  Put32(&header, 56);
  Put32(&header, static_cast<uint32_t>(std::llround(1e6 / fps)));   // µs per frame
  for (uint32_t v : {0u, 0u, 0x10u /* AVIF_HASINDEX */, 0u /* frames: Close() */, 0u, 1u /* streams */,
                     0u /* largest chunk: Close() */, w, h, 0u, 0u, 0u, 0u}) {
    Put32(&header, v);
  }
  PutFourcc(&header, "LIST");
  Put32(&header, 4 + 64 + 48);
  PutFourcc(&header, "strl");
  PutFourcc(&header, "strh");
  Put32(&header, 56);
  PutFourcc(&header, "vids");
  PutFourcc(&header, "MJPG");
  Put32(&header, 0);    // flags
  Put16(&header, 0);    // priority
  Put16(&header, 0);    // language
  for (uint32_t v : {0u /* initial frames */, scale, rate, 0u /* start */, 0u /* length: Close() */,
                     0u /* largest chunk: Close() */, 0xffffffffu /* quality: default */, 0u /* sample size */}) {
    Put32(&header, v);
  }
  for (uint16_t v : {uint16_t{0}, uint16_t{0}, static_cast<uint16_t>(w), static_cast<uint16_t>(h)}) Put16(&header, v);
  PutFourcc(&header, "strf");
  Put32(&header, 40);   // BITMAPINFOHEADER
  Put32(&header, 40);
  Put32(&header, w);
  Put32(&header, h);
  Put16(&header, 1);    // planes
  Put16(&header, 24);   // bits per pixel
  PutFourcc(&header, "MJPG");
  for (uint32_t v : {w * h * 3, 0u, 0u, 0u, 0u}) Put32(&header, v);
  PutFourcc(&header, "LIST");
  Put32(&header, 0);   // Close()
  PutFourcc(&header, "movi");
  Append(header.data(), header.size());
}

MjpegAviWriter::~MjpegAviWriter() {
  if (fd_ >= 0) close(fd_);
}

void MjpegAviWriter::Fail(const std::string& what, int error) const {
  throw EnvironmentError("--video: " + what + " '" + path_ + "': " + std::strerror(error));
}

void MjpegAviWriter::Append(const void* data, size_t bytes) {
  if (end_ + bytes > kMaxAviBytes) {
    throw EnvironmentError("--video: '" + path_ + "' would pass the 2 GiB an AVI 1.0 file holds (a shorter episode, "
                           "or a smaller image)");
  }
  const char* p = static_cast<const char*>(data);
  for (size_t done = 0; done < bytes;) {
    const ssize_t n = write(fd_, p + done, bytes - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail("cannot write", n < 0 ? errno : ENOSPC);   // a write of nothing: the disk is full
    done += static_cast<size_t>(n);
  }
  end_ += bytes;
}

void MjpegAviWriter::Patch(uint64_t at, uint32_t value) {
  std::string bytes;
  Put32(&bytes, value);
  const ssize_t n = pwrite(fd_, bytes.data(), 4, static_cast<off_t>(at));
  if (n != 4) Fail("cannot write", n < 0 ? errno : EIO);
}

void MjpegAviWriter::Write(const cv::Mat& bgr) {
  if (bgr.size() != size_ || bgr.type() != CV_8UC3) {
    throw std::logic_error("video: a frame of another size or type than the first");
  }
  std::vector<unsigned char> jpeg;
  if (!cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95})) {
    throw std::runtime_error("video: OpenCV could not encode a frame as JPEG");
  }
  const uint32_t length = static_cast<uint32_t>(jpeg.size());
  if (length % 2) jpeg.push_back(0);   // chunks are padded to an even length
  std::string chunk;
  PutFourcc(&chunk, "00dc");
  Put32(&chunk, length);
  const uint64_t offset = end_ - kMoviFourccAt;
  Append(chunk.data(), chunk.size());
  Append(jpeg.data(), jpeg.size());
  chunks_.emplace_back(static_cast<uint32_t>(offset), length);
  largest_ = std::max(largest_, length);
}

void MjpegAviWriter::Close() {
  const uint64_t movi_end = end_;
  std::string index;
  PutFourcc(&index, "idx1");
  Put32(&index, static_cast<uint32_t>(16 * chunks_.size()));
  for (const auto& [offset, length] : chunks_) {
    PutFourcc(&index, "00dc");
    Put32(&index, 0x10);   // AVIIF_KEYFRAME: every JPEG is one
    Put32(&index, offset);
    Put32(&index, length);
  }
  Append(index.data(), index.size());
  Patch(kRiffSizeAt, static_cast<uint32_t>(end_ - 8));
  Patch(kMoviSizeAt, static_cast<uint32_t>(movi_end - kMoviSizeAt - 4));
  Patch(kAvihTotalFramesAt, static_cast<uint32_t>(chunks_.size()));
  Patch(kAvihBufferAt, largest_ + 8);
  Patch(kStrhLengthAt, static_cast<uint32_t>(chunks_.size()));
  Patch(kStrhBufferAt, largest_ + 8);
  // what the page cache holds reaches the disk, or says why not (a full disk may tell only now)
  if (fsync(fd_) != 0) Fail("cannot write", errno);
  const int fd = fd_;
  fd_ = -1;
  if (close(fd) != 0) Fail("cannot close", errno);
}

VideoRecorder::VideoRecorder(const std::string& path, double fps) : path_(path), fps_(fps) {
  if (path.size() < 4 || path.substr(path.size() - 4) != ".avi") {
    throw UsageError("--video '" + path + "' must end in .avi (Motion-JPEG)");
  }
  const std::filesystem::path p(path);
  tmp_path_ = (p.parent_path() / (".tmp-" + std::to_string(getpid()) + "-" +
                                  p.filename().string())).string();
}

VideoRecorder::~VideoRecorder() {
  if (!finished_) {
    writer_.reset();
    std::remove(tmp_path_.c_str());
  }
}

void VideoRecorder::Add(const FrameView& frame) {
  const cv::Mat picture = DrawStereoFrame(frame);
  if (!writer_) writer_ = std::make_unique<MjpegAviWriter>(tmp_path_, fps_, picture.size());
  writer_->Write(picture);
}

bool VideoRecorder::Finish() {
  if (!writer_) return false;
  writer_->Close();
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) throw EnvironmentError("cannot write video '" + path_ + "': " + ec.message());
  finished_ = true;
  return true;
}

void VideoRecorder::Remove() {
  std::error_code ec;
  std::filesystem::remove(finished_ ? path_ : tmp_path_, ec);
}

}  // namespace servobench
