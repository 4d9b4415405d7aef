#include "perception/dots.h"

#include "config/config_error.h"

namespace servobench {

const char* DotColorName(int label) {
  static const char* kNames[] = {"red", "yellow", "green", "cyan", "blue", "magenta"};
  return label >= 0 && label < kMaxDots ? kNames[label] : "unknown";
}

bool DotDetection::all_found() const {
  for (bool f : found) if (!f) return false;
  return true;
}

bool DotDetection::any_at_border() const {
  for (size_t i = 0; i < dots.size(); ++i) if (found[i] && dots[i].touches_border) return true;
  return false;
}

std::string DotDetection::Missing() const {
  std::string out;
  for (size_t i = 0; i < found.size(); ++i) {
    if (!found[i]) out += (out.empty() ? "dot " : ", dot ") + std::to_string(i) + " (" + DotColorName(i) + ")";
  }
  return out;
}

namespace {

// the blob options that segment dot i's hue
BlobOptions DotBlobOptions(int i, const DotOptions& options) {
  BlobOptions blob;
  blob.min_area_px = options.min_area_px;
  blob.color.saturation_min = options.saturation_min;
  blob.color.value_min = options.value_min;
  // red's band wraps through H = 0 (ColorThresholds reads min > max as wrapping)
  blob.color.hue_min = (kDotHues[i] - options.hue_tolerance + 180) % 180;
  blob.color.hue_max = (kDotHues[i] + options.hue_tolerance) % 180;
  return blob;
}

// the next dot: the largest of its hue's blobs (largest first), if any
void AddDot(const std::vector<Blob>& found, DotDetection* d) {
  d->found.push_back(!found.empty());
  d->dots.push_back(found.empty() ? Blob{} : found.front());
}

}  // namespace

DotDetection DetectDots(const cv::Mat& bgr, int count, const DotOptions& options) {
  Require(count >= 1 && count <= kMaxDots, "dot count " + std::to_string(count) + " is out of range [1, 6]");
  DotDetection d;
  for (int i = 0; i < count; ++i) AddDot(DetectBlobs(bgr, DotBlobOptions(i, options)), &d);
  return d;
}

WindowedDotDetector::WindowedDotDetector(int count, const DotOptions& options) {
  Require(count >= 1 && count <= kMaxDots, "dot count " + std::to_string(count) + " is out of range [1, 6]");
  for (int i = 0; i < count; ++i) hues_.emplace_back(DotBlobOptions(i, options));
}

DotDetection WindowedDotDetector::Detect(const cv::Mat& bgr) {
  DotDetection d;
  for (WindowedBlobDetector& hue : hues_) AddDot(hue.Detect(bgr), &d);
  return d;
}

void WindowedDotDetector::Reset() {
  for (WindowedBlobDetector& hue : hues_) hue.Reset();
}

int WindowedDotDetector::windowed_hues() const {
  int n = 0;
  for (const WindowedBlobDetector& hue : hues_) n += hue.windowed();
  return n;
}

}  // namespace servobench
