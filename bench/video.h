#pragma once
// --video: both views side by side each cycle, current blobs (green: centroid and axis)
// over desired ones (red), as Motion-JPEG in an AVI container (OpenCV's built-in writer,
// no codec library needed). Written to a temporary file, renamed on Finish().

#include <memory>
#include <string>

#include <opencv2/videoio.hpp>

#include "harness/episode_record.h"

namespace servobench {

class VideoRecorder {
 public:
  /// path must end in ".avi"; throws UsageError otherwise, EnvironmentError if it cannot
  /// be opened.
  VideoRecorder(const std::string& path, double fps);
  ~VideoRecorder();   // removes the temporary file unless Finish() ran
  void Add(const FrameView& frame);
  void Finish();
  FrameSink Sink() {
    return [this](const FrameView& f) { Add(f); };
  }

 private:
  std::string path_, tmp_path_;
  double fps_;
  cv::VideoWriter writer_;
  bool finished_ = false;
};

/// The side-by-side picture of one cycle (also used for stills).
cv::Mat DrawStereoFrame(const FrameView& frame);

}  // namespace servobench
