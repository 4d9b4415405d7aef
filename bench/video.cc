#include "bench/video.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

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
    writer_.release();
    std::remove(tmp_path_.c_str());
  }
}

void VideoRecorder::Add(const FrameView& frame) {
  const cv::Mat picture = DrawStereoFrame(frame);
  if (!writer_.isOpened()) {
    writer_.open(tmp_path_, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps_, picture.size());
    if (!writer_.isOpened()) throw EnvironmentError("cannot open video file '" + tmp_path_ + "'");
  }
  writer_.write(picture);
}

void VideoRecorder::Finish() {
  writer_.release();
  std::error_code ec;
  std::filesystem::rename(tmp_path_, path_, ec);
  if (ec) throw EnvironmentError("cannot write video '" + path_ + "': " + ec.message());
  finished_ = true;
}

}  // namespace servobench
