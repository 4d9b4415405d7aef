#pragma once
// --video: both views side by side each cycle, current blobs (green: centroid and axis)
// over desired ones (red), as Motion-JPEG in an AVI container. The container is written
// here (MjpegAviWriter: OpenCV's own writer does not report a failed write, so a full disk
// left a truncated file and exit 0), into a temporary file renamed on Finish(); every
// write, the sync and the close are checked, and a failure is an EnvironmentError (exit 3)
// that leaves no file.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "harness/episode_record.h"

namespace servobench {

/// A Motion-JPEG AVI (1.0: RIFF, one video stream, an idx1 index), written frame by frame
/// to a new file; throws EnvironmentError naming the file and errno's text when a write,
/// the sync or the close fails, or the file would pass AVI 1.0's 2 GiB.
class MjpegAviWriter {
 public:
  MjpegAviWriter(const std::string& path, double fps, cv::Size size);
  ~MjpegAviWriter();   // closes the file if Close() did not (no check: the caller removes it)
  MjpegAviWriter(const MjpegAviWriter&) = delete;
  MjpegAviWriter& operator=(const MjpegAviWriter&) = delete;
  /// One frame (BGR, of the writer's size), as a JPEG of quality 95.
  void Write(const cv::Mat& bgr);
  /// The index and the header's counts, then fsync and close.
  void Close();
  int frames() const { return static_cast<int>(chunks_.size()); }

 private:
  void Append(const void* data, size_t bytes);           // at the end, all of it or throw
  void Patch(uint64_t at, uint32_t value);                 // a header's field, or throw
  [[noreturn]] void Fail(const std::string& what, int error) const;

  std::string path_;
  int fd_ = -1;
  cv::Size size_;
  uint64_t end_ = 0;                                       // the file's length so far
  std::vector<std::pair<uint32_t, uint32_t>> chunks_;      // each frame's offset in movi, its length
  uint32_t largest_ = 0;
};

class VideoRecorder {
 public:
  /// path must end in ".avi"; throws UsageError otherwise. The file is made at the first
  /// frame (EnvironmentError if it cannot be).
  VideoRecorder(const std::string& path, double fps);
  ~VideoRecorder();   // removes the temporary file unless Finish() ran
  void Add(const FrameView& frame);
  /// The video whole at its path (true), or EnvironmentError and no file; false, and no
  /// file, for an episode that ended before its first frame.
  bool Finish();
  /// Takes back a finished video (its record could not be written).
  void Remove();
  FrameSink Sink() {
    return [this](const FrameView& f) { Add(f); };
  }

 private:
  std::string path_, tmp_path_;
  double fps_;
  std::unique_ptr<MjpegAviWriter> writer_;
  bool finished_ = false;
};

/// The side-by-side picture of one cycle (also used for stills).
cv::Mat DrawStereoFrame(const FrameView& frame);

}  // namespace servobench
