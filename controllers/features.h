#pragma once
// What the blob servoing laws see: per blob the image features of both cameras and the
// stereo estimates, all computed with the *believed* calibration, and that calibration.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <opencv2/core.hpp>

#include "geometry/calibration.h"
#include "perception/blobs.h"   // RegionMoments

namespace servobench {

/// (u, v, θ): centroid in pixels and line angle of the blob's major axis (rad, in
/// (−π/2, π/2], direction (−sin θ, cos θ) in pixels; θ = 0 is vertical).
struct BlobImageFeature {
  double u = 0, v = 0, theta = 0;
  // the region perception measured on the rendered image: its area and central moments
  // in pixels (the image-moment laws'); zero where none was measured (ideal perception)
  double area_px = 0;
  RegionMoments moments;
};

struct StereoBlob {
  BlobImageFeature image[2];   // kLeft, kRight
  Eigen::Vector3d p_E = Eigen::Vector3d::Zero();   // the blob's 3D point (stereo), in E
  Eigen::Vector3d d_E = Eigen::Vector3d::UnitY();  // unit direction of its 3D axis, in E
  // each camera's interpretation plane of the blob's axis: unit normal in its own frame
  Eigen::Vector3d n_C[2] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX()};
};

struct StereoBlobObservation {
  std::vector<StereoBlob> blobs;   // in label order
  // 2: a stereo pair, every field above measured. 1: one camera (a free camera's mono
  // rig): only image[kLeft] is measured, the camera is calibration.camera[kLeft], and the
  // stereo estimates (p_E, d_E, n_C) are absent; a law that needs them refuses it.
  int cameras = 2;
  // the blobs have axes (the pliers' handles: θ and the stereo line estimates mean
  // something), not discs or dots whose θ is 0 by convention
  bool oriented_blobs = false;
  // where the scenario knows it (the free camera, the dots): each blob's true 3D point in
  // E, for laws told to take the true depth; empty elsewhere
  std::vector<Eigen::Vector3d> true_p_E;
  // what a law may know of the target (pose estimation from a model): the blobs' points
  // in the target frame T, in label order; empty where the scenario gives no model
  std::vector<Eigen::Vector3d> model_T;

  // what a law declares besides the features (observables.h, ObservationNeeds), empty
  // otherwise: each camera's image as the loop rendered and perturbed it (BGR, CV_8UC3,
  // top row first; in the desired observation, as rendered at the goal), in camera order;
  // each camera's rendered depth along its optical axis (CV_32F, metres; privileged);
  // and the scalar depth prior, the target's distance along the optical axis at the goal
  // (0 when not declared)
  std::vector<cv::Mat> images;
  std::vector<cv::Mat> depth_m;
  double depth_prior_m = 0;
};

}  // namespace servobench
