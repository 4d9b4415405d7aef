#include "perception/blobs.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "config/config_error.h"

namespace servobench {

void BlobOptions::Validate() const {
  color.Validate();
}

void ColorThresholds::Validate() const {
  if (saturation_min > saturation_max || value_min > value_max) {
    throw ConfigError("colour thresholds: a minimum exceeds its maximum");
  }
}

cv::Mat SegmentColor(const cv::Mat& bgr, const ColorThresholds& t) {
  // HSV's V is the largest channel, so a pixel whose largest channel lies outside
  // [value_min, value_max] is outside the box whatever its hue; most of a view is such
  // background (the pliers' black floor). Only the others go through OpenCV's conversion,
  // gathered into one row: the same per-pixel conversion, so the same mask.
  CV_Assert(bgr.type() == CV_8UC3);
  cv::Mat mask = cv::Mat::zeros(bgr.size(), CV_8U);
  std::vector<cv::Vec3b> candidates;
  std::vector<int> where;   // each candidate's offset in the mask
  for (int r = 0; r < bgr.rows; ++r) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(r);
    for (int c = 0; c < bgr.cols; ++c) {
      const int v = std::max({row[c][0], row[c][1], row[c][2]});
      if (v < t.value_min || v > t.value_max) continue;
      candidates.push_back(row[c]);
      where.push_back(r * bgr.cols + c);
    }
  }
  if (candidates.empty()) return mask;
  const cv::Mat packed(1, static_cast<int>(candidates.size()), CV_8UC3, candidates.data());
  cv::Mat hsv, inside;
  cv::cvtColor(packed, hsv, cv::COLOR_BGR2HSV);
  if (t.hue_min <= t.hue_max) {
    cv::inRange(hsv, cv::Scalar(t.hue_min, t.saturation_min, t.value_min),
                cv::Scalar(t.hue_max, t.saturation_max, t.value_max), inside);
  } else {  // wraps through red
    cv::Mat low, high;
    cv::inRange(hsv, cv::Scalar(0, t.saturation_min, t.value_min),
                cv::Scalar(t.hue_max, t.saturation_max, t.value_max), low);
    cv::inRange(hsv, cv::Scalar(t.hue_min, t.saturation_min, t.value_min),
                cv::Scalar(179, t.saturation_max, t.value_max), high);
    inside = low | high;
  }
  const uchar* in = inside.ptr<uchar>(0);
  uchar* out = mask.ptr<uchar>(0);
  for (size_t i = 0; i < where.size(); ++i) out[where[i]] = in[i];
  return mask;
}

cv::Mat Saturation(const cv::Mat& bgr) {
  cv::Mat hsv, channels[3];
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  cv::split(hsv, channels);
  return channels[1];
}

namespace {

// each blob's central moments to order 4 (RegionMoments), in a second pass over the
// labels once the centroids are known: summing about the centroid keeps the high orders
// exact where raw sums of absolute coordinates (640⁴ per pixel) would cancel
void AccumulateCentralMoments(const cv::Mat& labels, int x0, int y0, const std::vector<int>& index_of,
                              std::vector<Blob>* blobs) {
  for (int r = 0; r < labels.rows; ++r) {
    const int* row = labels.ptr<int>(r);
    for (int c = 0; c < labels.cols; ++c) {
      if (row[c] == 0 || index_of[row[c]] < 0) continue;
      Blob& b = (*blobs)[index_of[row[c]]];
      const double du = c + x0 - b.centroid.x(), dv = r + y0 - b.centroid.y();
      double u_power = 1;
      for (int p = 0; p <= 4; ++p, u_power *= du) {
        double v_power = 1;
        for (int q = 0; p + q <= 4; ++q, v_power *= dv) {
          if (p + q >= 2) b.moments.mu[p][q] += u_power * v_power;
        }
      }
    }
  }
}

// the components of `mask`, which holds the pixels of `window` of an image of size
// `image`, in the image's coordinates. The moment sums run over absolute pixel
// coordinates in row-major order, as for the whole image, so that a component's sums (and
// all that follows from them) are the same bits whichever window holds it.
WindowBlobs FindBlobsInWindow(const cv::Mat& mask, const cv::Rect& window, const cv::Size& image,
                              const BlobOptions& options) {
  WindowBlobs found;
  // label only the rectangle around the mask's pixels (the labelling costs per pixel and
  // most of a window is empty), and take each component's box from the moments' pass,
  // not from connectedComponentsWithStats (half the labelling's cost again)
  const cv::Rect tight = cv::boundingRect(mask);
  if (tight.empty()) return found;
  cv::Mat labels;
  const int n = cv::connectedComponents(mask(tight), labels, 8, CV_32S);
  const int x0 = window.x + tight.x, y0 = window.y + tight.y;
  // raw moments up to second order per label, accumulated in one pass over absolute
  // coordinates in row-major order (the same sums, in the same order, as the whole
  // image's), and each label's bounding box
  struct Sums {
    double m00 = 0, m10 = 0, m01 = 0, m20 = 0, m11 = 0, m02 = 0;
    int left = INT_MAX, top = INT_MAX, right = INT_MIN, bottom = INT_MIN;   // inclusive
  };
  std::vector<Sums> sums(n);
  for (int r = 0; r < labels.rows; ++r) {
    const int* row = labels.ptr<int>(r);
    const double y = r + y0;
    for (int c = 0; c < labels.cols; ++c) {
      const int l = row[c];
      if (l == 0) continue;
      const double x = c + x0;
      Sums& s = sums[l];
      s.m00 += 1;
      s.m10 += x;
      s.m01 += y;
      s.m20 += x * x;
      s.m11 += x * y;
      s.m02 += y * y;
      s.left = std::min(s.left, c + x0), s.right = std::max(s.right, c + x0);
      s.top = std::min(s.top, r + y0), s.bottom = std::max(s.bottom, r + y0);
    }
  }
  std::vector<int> index_of(n, -1);   // each label's blob in found.blobs (−1: none)
  for (int l = 1; l < n; ++l) {
    const cv::Rect box(cv::Point(sums[l].left, sums[l].top), cv::Point(sums[l].right + 1, sums[l].bottom + 1));
    // an edge of the window that is not the image's own: what reaches it may go on beyond
    if ((box.x == window.x && window.x > 0) || (box.y == window.y && window.y > 0) ||
        (box.br().x == window.br().x && window.br().x < image.width) ||
        (box.br().y == window.br().y && window.br().y < image.height)) {
      found.cut_by_window = true;
    }
    const Sums& s = sums[l];
    if (s.m00 < options.min_area_px) continue;
    Blob b;
    b.area_px = s.m00;
    b.centroid = {s.m10 / s.m00, s.m01 / s.m00};
    // central moments normalised by area: the inertia tensor of the region
    const double mu20 = s.m20 / s.m00 - b.centroid.x() * b.centroid.x();
    const double mu02 = s.m02 / s.m00 - b.centroid.y() * b.centroid.y();
    const double mu11 = s.m11 / s.m00 - b.centroid.x() * b.centroid.y();
    b.axis_angle = WrapLineAngle(0.5 * std::atan2(2 * mu11, mu20 - mu02));
    b.theta = WrapLineAngle(b.axis_angle - M_PI / 2);
    const double half_trace = 0.5 * (mu20 + mu02);
    const double root = std::sqrt(0.25 * (mu20 - mu02) * (mu20 - mu02) + mu11 * mu11);
    const double major = half_trace + root, minor = std::max(half_trace - root, 1e-12);
    b.elongation = std::sqrt(major / minor);
    b.axis_reliable = b.elongation >= options.min_elongation;
    b.bounding_box = box;
    b.touches_border = box.x == 0 || box.y == 0 || box.br().x == image.width || box.br().y == image.height;
    index_of[l] = static_cast<int>(found.blobs.size());
    found.blobs.push_back(b);
  }
  AccumulateCentralMoments(labels, x0, y0, index_of, &found.blobs);
  // largest first; equal areas by position, so that the order depends on the blobs alone
  // and not on how the labelling numbered them (a window numbers them differently)
  std::sort(found.blobs.begin(), found.blobs.end(), [](const Blob& a, const Blob& b) {
    if (a.area_px != b.area_px) return a.area_px > b.area_px;
    if (a.centroid.y() != b.centroid.y()) return a.centroid.y() < b.centroid.y();
    return a.centroid.x() < b.centroid.x();
  });
  return found;
}

}  // namespace

std::vector<Blob> FindBlobs(const cv::Mat& mask, const BlobOptions& options) {
  return FindBlobsInWindow(mask, cv::Rect(0, 0, mask.cols, mask.rows), mask.size(), options).blobs;
}

std::vector<Blob> DetectBlobs(const cv::Mat& bgr, const BlobOptions& options) {
  return FindBlobs(SegmentColor(bgr, options.color), options);
}

WindowBlobs DetectBlobsInWindow(const cv::Mat& bgr, const cv::Rect& window, const BlobOptions& options) {
  const cv::Rect clipped = window & cv::Rect(0, 0, bgr.cols, bgr.rows);
  if (clipped.empty()) {
    throw std::out_of_range("blob window (" + std::to_string(window.x) + ", " + std::to_string(window.y) + ", " +
                            std::to_string(window.width) + " x " + std::to_string(window.height) +
                            ") does not overlap the image");
  }
  // colour conversion and thresholds are per pixel: the window's mask is the crop of the
  // whole image's
  return FindBlobsInWindow(SegmentColor(bgr(clipped), options.color), clipped, bgr.size(), options);
}

}  // namespace servobench
